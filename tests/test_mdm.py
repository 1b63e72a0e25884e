"""Message-Driven Machines, tick by tick: every rule of ``taskmatrix.mdm.machine``.

The states are small programs (``count`` from test_executor: completes after N ticks, fails at
step K, claims resources) on a handmade world: each test scripts time and asserts every
message, its time and its order. The checks of behaviour files and of the builder follow.
"""

from __future__ import annotations

import textwrap

import pytest

from handmade import Count, kinds, make_executor
from skips_in_ci import under_ci
from taskmatrix.errors import ProgramError
from taskmatrix.failures import FailureKind
from taskmatrix.mdm import MachineBuilder, load_behaviour, to_dot, to_mermaid
from taskmatrix.mdm.machine import Machine
from taskmatrix.tasks import PRIMITIVES
from taskmatrix.tasks.base import TaskStatus
from taskmatrix.world.scene import load_scene


@pytest.fixture(scope="module")
def scene(living_room_path):
    return load_scene(living_room_path)


@pytest.fixture
def executor(scene):
    return make_executor(scene)


@pytest.fixture(autouse=True)
def count_task(monkeypatch):
    monkeypatch.setitem(PRIMITIVES, "count", Count)


def run_ticks(executor, n):
    for _ in range(n):
        executor.tick()


def endings(executor):
    return [(k, s, t) for k, s, t in kinds(executor.heard) if k != "planning-started"]


def states_of(spec_builder):
    return Machine(spec_builder.build())


# -- rule 1, 2, 3, 6: start, execute, transitions, completion --------------------------------------
def test_a_sequence_runs_state_after_state_and_completes_in_the_last_ones_tick(executor):
    m = states_of(MachineBuilder("seq").state("a", "count", ticks=2)
                  .state("b", "count", ticks=1).start("a")
                  .on("a", "task-complete", execute="b"))
    executor.start(m)
    assert kinds(executor.heard) == []
    run_ticks(executor, 2)
    assert endings(executor) == [("task-complete", "seq/a", 0.02)]
    assert m.running, "b was started in tick 2 and runs from tick 3 on"
    b = m.current["b"]
    assert b.running and b.started_at == 0.02 and b.steps == 0
    executor.tick()
    assert endings(executor) == [("task-complete", "seq/a", 0.02),
                                 ("task-complete", "seq/b", 0.03),
                                 ("task-complete", "seq", 0.03)]
    assert m.status is TaskStatus.COMPLETE and executor.heard[-1].data == {
        "states": {"a": 1, "b": 1}}
    assert executor.trace.timings["seq/b"].parent == "seq"


def test_several_states_run_at_once_and_the_machine_waits_for_all(executor):
    m = states_of(MachineBuilder("par").state("a", "count", ticks=1, claims=["head"])
                  .state("b", "count", ticks=3, claims=["right_arm"]).start("a", "b"))
    executor.start(m)
    executor.tick()
    assert endings(executor) == [("task-complete", "par/a", 0.01)]
    assert m.running
    run_ticks(executor, 2)
    assert endings(executor)[-2:] == [("task-complete", "par/b", 0.03),
                                      ("task-complete", "par", 0.03)]


def test_transitions_fire_in_written_order_and_take_terminate_execute_send_in_order(executor):
    m = states_of(MachineBuilder("order").state("a", "count", ticks=1)
                  .state("b", "count", ticks=None).state("c", "count", ticks=None)
                  .start("a", "b")
                  .on("a", "task-complete", execute="c", terminate="b", send="a_done")
                  .on("c", "task-complete", execute="b"))
    executor.start(m)
    executor.tick()
    assert [(k, s) for k, s, _ in endings(executor)] == [
        ("task-complete", "order/a"), ("force-quit", "order/b"), ("a_done", "order")]
    assert m.current["c"].running and not m.current["b"].running


def test_a_state_can_be_executed_again_after_it_ended_as_a_new_instance(executor):
    m = states_of(MachineBuilder("loop").param("times", "integer", default=2)
                  .state("a", "count", ticks=1).state("b", "count", ticks=1).start("a")
                  .on("a", "task-complete", execute="b")
                  .on("b", "task-complete", execute="a", terminate="b"))
    executor.start(m)
    run_ticks(executor, 4)
    names = [s for _, s, _ in endings(executor)]
    assert names == ["loop/a", "loop/b", "loop/a#2", "loop/b#2"]
    assert m.runs == {"a": 3, "b": 2} and m.running


# -- rule 2: executing a running state ------------------------------------------------------------
def test_executing_a_running_state_does_nothing(executor):
    m = states_of(MachineBuilder("again").state("a", "count", ticks=1)
                  .state("b", "count", ticks=3).start("a", "b")
                  .on("a", "task-complete", execute="b"))
    executor.start(m)
    b = m.current["b"]
    executor.tick()
    assert m.current["b"] is b and b.steps == 1, "the running instance goes on"
    assert m.ignored == [(0.01, "b")] and m.runs["b"] == 1
    run_ticks(executor, 2)
    assert endings(executor)[-2:] == [("task-complete", "again/b", 0.03),
                                      ("task-complete", "again", 0.03)]


# -- rule 4: terminate -----------------------------------------------------------------------------
def test_terminate_force_quits_a_running_state_and_its_force_quit_is_heard(executor):
    m = states_of(MachineBuilder("term").state("watch", "count", ticks=None, claims=["head"])
                  .state("work", "count", ticks=2).state("after", "count", ticks=1)
                  .start("watch", "work")
                  .on("work", "task-complete", terminate="watch")
                  .on("watch", "force-quit", execute="after"))
    executor.start(m)
    watch = m.current["watch"]
    run_ticks(executor, 2)
    assert endings(executor) == [("task-complete", "term/work", 0.02),
                                 ("force-quit", "term/watch", 0.02)]
    assert watch.status is TaskStatus.QUIT and watch.calls[-1] == "stop@0.02"
    assert "head" not in executor.claims, "a terminated state releases its resources"
    executor.tick()
    assert endings(executor)[-2:] == [("task-complete", "term/after", 0.03),
                                      ("task-complete", "term", 0.03)]


def test_terminating_a_state_that_is_not_running_does_nothing(executor):
    m = states_of(MachineBuilder("idle").state("a", "count", ticks=1)
                  .state("never", "count", ticks=1).start("a")
                  .on("a", "task-complete", terminate="never"))
    executor.start(m)
    executor.tick()
    assert endings(executor) == [("task-complete", "idle/a", 0.01),
                                 ("task-complete", "idle", 0.01)]


# -- rule 5: failures ------------------------------------------------------------------------------
def test_an_uncaught_failure_force_quits_the_others_and_fails_with_the_cause(executor):
    m = states_of(MachineBuilder("boom").state("a", "count", ticks=5, fail_at=2)
                  .state("b", "count", ticks=None).start("a", "b"))
    executor.start(m)
    run_ticks(executor, 2)
    assert endings(executor) == [("task-failed", "boom/a", 0.02),
                                 ("force-quit", "boom/b", 0.02),
                                 ("task-failed", "boom", 0.02)]
    failed = executor.heard[-1]
    assert failed.reason == "a: it failed at step 2"
    assert failed.causes == ("boom/a: it failed at step 2",)
    assert failed.failure_kind is FailureKind.INTERNAL, "count's failure's kind, passed up"
    assert m.current["b"].status is TaskStatus.QUIT
    executor.tick()
    assert len(endings(executor)) == 3, "nothing runs after the machine failed"


def test_a_state_that_cannot_be_built_fails_the_machine_as_bad_input(executor):
    m = Machine(MachineBuilder("bad").param("n", "integer", required=True)
                .state("w", "wave", times="$n").start("w").build(), n=0)
    executor.start(m)
    assert endings(executor) == [("task-failed", "bad", 0.0)]
    failed = executor.heard[-1]
    assert failed.reason == "state 'w' cannot start: wave: parameter 'times' is at least 1"
    assert failed.failure_kind is FailureKind.BAD_INPUT


def test_a_caught_failure_takes_the_other_path(executor):
    m = states_of(MachineBuilder("catch").state("try", "count", ticks=5, fail_at=1)
                  .state("other", "count", ticks=1).start("try")
                  .on("try", "task-failed", execute="other"))
    executor.start(m)
    run_ticks(executor, 2)
    assert endings(executor) == [("task-failed", "catch/try", 0.01),
                                 ("task-complete", "catch/other", 0.02),
                                 ("task-complete", "catch", 0.02)]


def clash(order: tuple[str, str]) -> Machine:
    return states_of(MachineBuilder("clash").state("a", "count", ticks=1, claims=["head"])
                     .state("b", "count", ticks=None, claims=["head", "base"])
                     .state("c", "count", ticks=1)
                     .start(*order).on("a", "task-failed", execute="c")
                     .on("b", "task-failed", execute="c"))


def test_a_state_that_fails_to_start_is_heard_in_the_same_tick(executor):
    """A resource conflict fails states at their start; their failures are handled before
    the machine could think every state was done (the live rule)."""
    m = clash(("a", "b"))
    executor.start(m)
    assert endings(executor) == [("task-failed", "clash/a", 0.0),
                                 ("task-failed", "clash/b", 0.0)]
    assert m.running and m.current["c"].running
    executor.tick()
    assert endings(executor)[-2:] == [("task-complete", "clash/c", 0.01),
                                      ("task-complete", "clash", 0.01)]


@pytest.mark.parametrize("order", [("a", "b"), ("b", "a")])
def test_states_started_together_that_claim_one_resource_both_fail_whatever_their_order(
        scene, order):
    """Rule 10: neither of two states started together that claim the head starts, in
    either order of the list; each says the resource and both states."""
    executor = make_executor(scene)
    executor.start(clash(order))
    failed = sorted((m.source, m.failure_kind, m.reason) for m in executor.heard
                    if m.kind == "task-failed")
    why = ("resource 'head' is claimed by both 'clash/a' and 'clash/b', started together: "
           "neither starts")
    assert failed == [("clash/a", "resource", why), ("clash/b", "resource", why)]
    assert executor.claims == {}


def test_a_state_whose_resource_an_earlier_state_holds_fails_alone_naming_the_holder(executor):
    m = states_of(MachineBuilder("late").state("a", "count", ticks=3, claims=["head"])
                  .state("go", "count", ticks=1)
                  .state("b", "count", ticks=1, claims=["head"])
                  .start("a", "go").on("go", "task-complete", execute="b"))
    executor.start(m)
    executor.tick()
    assert ("task-failed", "late/b", 0.01) in endings(executor)
    assert "held by 'late/a'" in [x for x in executor.heard if x.source == "late/b"][0].reason


# -- rules 7, 8: nesting ---------------------------------------------------------------------------
def inner() -> MachineBuilder:
    return (MachineBuilder("inner").param("n", "integer", required=True)
            .state("x", "count", ticks="$n")
            .state("y", "count", ticks=1, fail_at=1, fail_kind="collision")
            .start("x").on("x", "task-complete", execute="y", send="half_way"))


def test_machines_nest_parameters_go_down_and_user_messages_come_up(executor):
    m = states_of(MachineBuilder("outer").state("sub", machine=inner(), n=2)
                  .state("note", "count", ticks=1).state("fallback", "count", ticks=1)
                  .start("sub")
                  .on("sub", "half_way", execute="note")
                  .on("sub", "task-failed", execute="fallback"))
    executor.start(m)
    run_ticks(executor, 2)
    sub = m.current["sub"]
    assert isinstance(sub, Machine) and sub.params == {"n": 2}
    assert [(k, s) for k, s, _ in endings(executor)] == [
        ("task-complete", "outer/sub/x"), ("half_way", "outer/sub")]
    executor.tick()
    # y and note were both started in tick 2 (y first): stepped in that order in tick 3, their
    # messages are queued in that order, and sub's failure, sent while y's is handled, after
    assert [(k, s) for k, s, _ in endings(executor)][2:] == [
        ("task-failed", "outer/sub/y"), ("task-complete", "outer/note"),
        ("task-failed", "outer/sub")]
    failed = next(h for h in executor.heard if h.source == "outer/sub"
                  and h.kind == "task-failed")
    assert failed.causes == ("outer/sub/y: it failed at step 1",)
    executor.tick()
    assert endings(executor)[-2:] == [("task-complete", "outer/fallback", 0.04),
                                      ("task-complete", "outer", 0.04)]


def test_an_uncaught_failure_passes_up_with_the_whole_cause_chain(executor):
    m = states_of(MachineBuilder("top").state("mid", machine=inner(), n=1).start("mid"))
    executor.start(m)
    run_ticks(executor, 2)
    failed = executor.heard[-1]
    assert (failed.kind, failed.source) == ("task-failed", "top")
    assert failed.reason == "mid/y: it failed at step 1", "the primitive's reason, named"
    assert failed.causes == ("top/mid: y: it failed at step 1",
                             "top/mid/y: it failed at step 1")
    by_source = {h.source: h.failure_kind for h in executor.heard if h.kind == "task-failed"}
    assert by_source == {"top/mid/y": "collision", "top/mid": "collision", "top": "collision"}, \
        "the kind of the primitive's failure comes up through every machine"
    assert m.failure_kind is FailureKind.COLLISION
    assert executor.trace.timings["top"].kind is FailureKind.COLLISION


def recovering() -> MachineBuilder:
    """A first try that fails (caught), then a fallback that fails too (uncaught)."""
    return (MachineBuilder("rec").state("first", "count", ticks=2, fail_at=1,
                                        fail_kind="collision")
            .state("fallback", "count", ticks=3, fail_at=2, fail_kind="bad-input")
            .start("first").on("first", "task-failed", execute="fallback"))


def test_a_failure_names_the_first_failure_that_made_it_fail_not_only_the_last(executor):
    m = states_of(MachineBuilder("top").state("job", machine=recovering()).start("job"))
    executor.start(m)
    run_ticks(executor, 4)
    failed = executor.heard[-1]
    assert (failed.kind, failed.source) == ("task-failed", "top")
    assert failed.reason == ("job/first: it failed at step 1; then job/fallback: it failed at "
                             "step 2")
    job = next(h for h in executor.heard if h.source == "top/job" and h.kind == "task-failed")
    assert job.reason == "first: it failed at step 1; then fallback: it failed at step 2"
    assert failed.causes == ("top/job/first: it failed at step 1",
                             "top/job: first: it failed at step 1; then fallback: it failed "
                             "at step 2",
                             "top/job/fallback: it failed at step 2"), "each once"
    assert failed.failure_kind is FailureKind.BAD_INPUT, "the kind of the one that ended it"
    assert (m.first[0], m.last[0]) == ("top/job/first", "top/job/fallback")



def test_a_machine_force_quit_from_outside_force_quits_its_states(executor):
    m = states_of(MachineBuilder("long").state("a", "count", ticks=None)
                  .state("b", "count", ticks=None).start("a", "b"))
    executor.start(m)
    executor.tick()
    m.force_quit(executor, "enough")
    executor._deliver()
    assert [(k, s) for k, s, _ in endings(executor)] == [
        ("force-quit", "long/a"), ("force-quit", "long/b"), ("force-quit", "long")]


def test_machine_parameters_are_checked_when_it_is_made():
    spec = inner().build()
    with pytest.raises(ProgramError, match="needs parameter 'n'"):
        Machine(spec)
    with pytest.raises(ProgramError, match="parameter 'n' is a integer, got 'two'"):
        Machine(spec, n="two")
    with pytest.raises(ProgramError, match="has no parameter 'm'"):
        Machine(spec, n=1, m=2)


# -- rule 9: lists, selectors and foreach (taskmatrix.mdm.foreach) ------------------------------
def test_foreach_runs_one_element_after_the_other_and_completes_with_the_last(executor):
    m = states_of(MachineBuilder("loop").param("ns", "list", items="integer", default=[2, 1])
                  .state("each", "count", foreach="$ns", as_="n", ticks="$n")
                  .state("after", "count", ticks=1).start("each")
                  .on("each", "task-complete", execute="after"))
    executor.start(m)
    run_ticks(executor, 4)
    assert endings(executor) == [("task-complete", "loop/each[0]", 0.02),
                                 ("task-complete", "loop/each[1]", 0.03),
                                 ("task-complete", "loop/each", 0.03),
                                 ("task-complete", "loop/after", 0.04),
                                 ("task-complete", "loop", 0.04)]
    each = m.current["each"]
    assert each.current.params["ticks"] == 1 and each.task_name == "machine"


def test_foreach_over_an_empty_list_completes_at_its_start(executor):
    m = Machine(MachineBuilder("none").param("ns", "list", items="integer", default=[1])
                .state("each", "count", foreach="$ns", as_="n", ticks="$n")
                .start("each").build(), ns=[])
    executor.start(m)
    assert endings(executor) == [("task-complete", "none/each", 0.0),
                                 ("task-complete", "none", 0.0)]


def test_an_element_that_fails_fails_the_foreach_and_the_rest_do_not_run(executor):
    m = states_of(MachineBuilder("stop").param("ns", "list", default=[1, 2, 1])
                  .state("each", "count", foreach="$ns", as_="n", ticks=5, fail_at="$n",
                         fail_kind="collision").start("each"))
    executor.start(m)
    run_ticks(executor, 6)
    assert endings(executor) == [("task-failed", "stop/each[0]", 0.01),
                                 ("task-failed", "stop/each", 0.01),
                                 ("task-failed", "stop", 0.01)]
    failed = executor.heard[-1]
    assert failed.reason == "each: element 0 (1) failed: it failed at step 1"
    assert failed.causes == ("stop/each: element 0 (1) failed: it failed at step 1",
                             "stop/each[0]: it failed at step 1")
    assert failed.failure_kind is FailureKind.COLLISION


def test_a_foreach_force_quit_from_outside_force_quits_its_element(executor):
    m = states_of(MachineBuilder("long").param("ns", "list", default=[None, None])
                  .state("each", "count", foreach="$ns", as_="n", ticks="$n").start("each"))
    executor.start(m)
    executor.tick()
    m.force_quit(executor, "enough")
    executor._deliver()
    assert [(k, s) for k, s, _ in endings(executor)] == [
        ("force-quit", "long/each[0]"), ("force-quit", "long/each"), ("force-quit", "long")]


def test_a_foreach_over_records_binds_their_fields(executor):
    m = states_of(MachineBuilder("pairs")
                  .param("moves", "list", items={"steps": "integer", "at": "integer"},
                         default=[{"steps": 3, "at": 2}, {"steps": 1, "at": -1}])
                  .state("each", "count", foreach="$moves", as_="move", ticks="$move.steps",
                         fail_at="$move.at").start("each"))
    executor.start(m)
    run_ticks(executor, 3)
    assert endings(executor)[:2] == [("task-failed", "pairs/each[0]", 0.02),
                                     ("task-failed", "pairs/each", 0.02)]
    assert "element 0 (steps=3, at=2) failed" in executor.heard[-1].reason


def test_a_selector_is_every_object_of_the_scene_with_that_tag_still_there(executor):
    spec = (MachineBuilder("sweep").param("pieces", "list", items="string",
                                           default={"tagged": "debris"})
            .state("each", "count", foreach="$pieces", as_="piece", ticks=1)
            .start("each").build())
    executor.state.removed.add("debris_2")
    m = Machine(spec)
    assert m.params["pieces"] == {"tagged": "debris"}, "resolved when the machine starts"
    executor.start(m)
    assert m.params["pieces"] == ["debris_1", "debris_3", "debris_4"], "in the scene's order"
    run_ticks(executor, 3)
    assert [s for k, s, _ in endings(executor)] == [
        "sweep/each[0]", "sweep/each[1]", "sweep/each[2]", "sweep/each", "sweep"]
    assert [m.current["each"].items] == [["debris_1", "debris_3", "debris_4"]]


def test_an_element_whose_object_went_before_its_turn_is_skipped(executor):
    """Sweeping one piece may take in the next: its turn is skipped, not failed."""
    spec = (MachineBuilder("sweep").param("pieces", "list", items="string",
                                           default={"tagged": "debris"})
            .state("each", "count", foreach="$pieces", as_="piece", ticks=1)
            .start("each").build())
    m = Machine(spec)
    executor.start(m)
    executor.state.removed |= {"debris_2", "debris_4"}  # taken in while debris_1 is swept
    run_ticks(executor, 3)
    assert [s for k, s, _ in endings(executor)] == [
        "sweep/each[0]", "sweep/each[1]", "sweep/each", "sweep"]
    assert m.current["each"].current.name == "sweep/each[1]"
    done = next(h for h in executor.heard if h.source == "sweep/each")
    assert done.data["skipped"] == ["debris_2", "debris_4"]


def test_user_messages_of_the_elements_come_up_as_the_foreach_states(executor):
    m = states_of(MachineBuilder("outer").param("ns", "list", items="integer", default=[1, 1])
                  .state("each", machine=inner(), foreach="$ns", as_="k", n="$k")
                  .state("note", "count", ticks=1).start("each")
                  .on("each", "half_way", execute="note")
                  .on("each", "task-failed", execute="note"))
    executor.start(m)
    run_ticks(executor, 1)
    assert [(k, s) for k, s, _ in endings(executor)][:2] == [
        ("task-complete", "outer/each[0]/x"), ("half_way", "outer/each[0]")]
    assert ("half_way", "outer/each") in [(k, s) for k, s, _ in endings(executor)]


def test_a_selector_of_a_tag_that_no_object_has_fails_the_machine_as_bad_input(executor):
    spec = (MachineBuilder("sweep").param("pieces", "list", items="string",
                                           default={"tagged": "debris"})
            .state("each", "count", foreach="$pieces", as_="piece", ticks=1)
            .start("each").build())
    m = Machine(spec, pieces={"tagged": "crumbs"})
    executor.start(m)
    assert endings(executor) == [("task-failed", "sweep", 0.0)]
    failed = executor.heard[-1]
    assert failed.failure_kind is FailureKind.BAD_INPUT
    assert failed.reason == ("parameter 'pieces': no object of scene 'living_room' is tagged "
                             "'crumbs'; its tags: debris")


def test_list_parameters_are_checked_element_by_element():
    spec = (MachineBuilder("typed").param("pieces", "list", items="string", default=["a"])
            .param("moves", "list", items={"object": "string", "place": "string"},
                   default=[])
            .state("each", "count", foreach="$pieces", as_="piece", ticks=1)
            .start("each").build())
    with pytest.raises(ProgramError, match=r"'pieces' is a list of string, got \['a', 2\]"):
        Machine(spec, pieces=["a", 2])
    with pytest.raises(ProgramError, match=r"'moves' is a list of \{object: string, place: "
                                           r"string\}, got \[\{'object': 'ball'\}\]"):
        Machine(spec, moves=[{"object": "ball"}])
    with pytest.raises(ProgramError, match="'moves' is a list of"):
        Machine(spec, moves={"tagged": "toy"})  # a selector stands for names only
    assert Machine(spec, pieces={"tagged": "toy"}).params["pieces"] == {"tagged": "toy"}


LOOP = """\
machine: sweep
params:
  pieces: {type: list, items: string, default: {tagged: debris}}
  moves: {type: list, items: {object: string, place: string}, default: []}
states:
  look: {foreach: $pieces, as: piece, task: fixate, args: {target: $piece}}
  move: {foreach: $moves, as: move, task: position,
         args: {object: $move.object, target: $move.place}}
start: [look, move]
"""


def test_a_good_loop_file_loads(tmp_path):
    spec = load_behaviour(write(tmp_path, LOOP))
    assert spec.states["look"].foreach == "$pieces" and spec.states["move"].loop == "move"
    assert spec.params["moves"].items == {"object": "string", "place": "string"}
    assert "for each piece in $pieces" in to_dot(spec)


@pytest.mark.parametrize("old, new, line, field, message", [
    ("foreach: $pieces,", "foreach: $piece,", 6, "states.look.foreach",
     "'foreach' names a list parameter of machine 'sweep' as '$name'; got '$piece'; its "
     "lists: pieces, moves"),
    (" as: piece,", "", 6, "states.look.as", "a 'foreach' needs 'as'"),
    ("as: piece,", "as: pieces,", 6, "states.look.as", "'pieces' is already a parameter"),
    ("object: $move.object", "object: $pieces", 8, "states.move.args.object",
     "'$pieces' is a list of string"),
    ("$move.place}", "$move.shelf}", 8, "states.move.args.target",
     "'$move.shelf': 'move' has no field 'shelf'; its fields: object, place"),
    ("target: $piece}", "target: $piece.colour}", 6, "states.look.args.target",
     "'$piece.colour': 'piece' is a string, not a record of fields"),
    ("items: string,", "items: lists,", 3, "params.pieces.items", "an item's type is one of"),
    ("{type: list, items: string", "{type: string, items: string", 3, "params.pieces.items",
     "'items' is for a list"),
    ("default: {tagged: debris}", "default: {tags: debris}", 3, "params.pieces",
     "the default {'tags': 'debris'} is not of type list of string (nor a selector"),
    ("default: []", "default: [{object: ball}]", 4, "params.moves",
     "is not of type list of {object: string, place: string}"),
    ("as: piece, task", "as: piece, hand: left, task", 6, "states.look.hand",
     "unknown field 'hand'"),
])
def test_bad_loops_name_the_file_line_and_field(tmp_path, old, new, line, field, message):
    assert old in LOOP
    path = write(tmp_path, LOOP.replace(old, new))
    with pytest.raises(ProgramError) as err:
        load_behaviour(path)
    assert err.value.file == str(path)
    assert (err.value.line, err.value.field) == (line, field)
    assert message in err.value.message


# -- checks before anything runs ----------------------------------------------------------------
GOOD = """\
machine: put_down
params:
  object: {type: string, default: ball}
states:
  look: {task: fixate, args: {target: $object}}
  place: {task: position, args: {object: $object, target: table}}
  let_go: {task: release, args: {hand: right}}
start: [look, place]
transitions:
  - {from: place, on: task-complete, execute: let_go}
  - {from: let_go, on: task-complete, terminate: look}
"""


def write(tmp_path, text, name="m.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def test_a_good_file_loads_and_draws_itself(tmp_path):
    spec = load_behaviour(write(tmp_path, GOOD))
    assert spec.start == ("look", "place") and spec.check() == []
    dot, mermaid = to_dot(spec), to_mermaid(spec)
    assert "m_place -> m_let_go" in dot and "style=dashed" in dot
    assert "m_let_go --> m_look: task-complete / terminate" in mermaid


@pytest.mark.parametrize("old, new, line, field, message", [
    ("task: fixate", "task: fixat", 5, "states.look.task", "unknown task 'fixat'"),
    ("execute: let_go}", "execute: letgo}", 10, "transitions[0].execute", "no state 'letgo'"),
    ("from: let_go", "from: drop", 11, "transitions[1].from", "no state 'drop'"),
    ("on: task-complete, execute", "on: task-done, execute", 10, "transitions[0].on",
     "state 'place' never sends message 'task-done'"),
    ("target: $object}", "target: $thing}", 5, "states.look.args.target",
     "'$thing' names no parameter"),
    ("hand: right", "hand: 3", 7, "states.let_go.args.hand", "must be a string"),
    ("hand: right", "hand: middle", 7, "states.let_go.args.hand", "is one of left, right"),
    ("args: {hand: right}", "args: {hand: right, speed: 2}", 7, "states.let_go.args.speed",
     "release has no parameter 'speed'"),
    ("{type: string, default: ball}", "{type: integer, default: 3}", 5,
     "states.look.args.target", "'$object' is a integer"),
    ("start: [look, place]", "start: [look, place, fly]", 8, "start", "no state 'fly'"),
    ("params:", "parms:", 3, "parms", "unknown field 'parms' (did you mean 'params'?)"),
])
def test_bad_files_name_the_file_line_and_field(tmp_path, old, new, line, field, message):
    assert old in GOOD
    path = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(ProgramError) as err:
        load_behaviour(path)
    assert err.value.file == str(path)
    assert (err.value.line, err.value.field) == (line, field)
    assert message in err.value.message


def test_a_state_that_can_never_start_is_a_warning(tmp_path):
    text = GOOD.replace("states:\n", "states:\n  spare: {task: release, args: {hand: left}}\n")
    spec = load_behaviour(write(tmp_path, text))
    warnings = spec.check()
    assert len(warnings) == 1 and "state 'spare' can never start" in warnings[0]
    assert ":5: states.spare" in warnings[0]


def test_nested_files_cycles_and_missing_files(tmp_path):
    write(tmp_path, """\
        machine: a
        states: {b: {machine: b.yaml}}
        start: [b]
        """, "a.yaml")
    write(tmp_path, """\
        machine: b
        states: {a: {machine: a.yaml}}
        start: [a]
        """, "b.yaml")
    with pytest.raises(ProgramError, match="machines nest in a cycle: a.yaml -> b.yaml -> a"):
        load_behaviour(tmp_path / "a.yaml")
    missing = write(tmp_path, """\
        machine: c
        states: {x: {machine: nowhere.yaml}}
        start: [x]
        """, "c.yaml")
    with pytest.raises(ProgramError) as err:
        load_behaviour(missing)
    assert (err.value.line, err.value.field) == (2, "states.x.machine")
    assert "no behaviour file 'nowhere.yaml'" in err.value.message


def test_user_messages_must_be_sent_by_the_nested_machine(tmp_path):
    write(tmp_path, """\
        machine: inner
        states: {x: {task: release, args: {hand: left}}}
        start: [x]
        transitions: [{from: x, on: task-complete, send: halfway}]
        """, "inner.yaml")
    outer = write(tmp_path, """\
        machine: outer
        states:
          sub: {machine: inner.yaml}
          y: {task: release, args: {hand: right}}
        start: [sub]
        transitions:
          - {from: sub, on: half-way, execute: y}
        """, "outer.yaml")
    with pytest.raises(ProgramError, match="never sends message 'half-way'.*halfway"):
        load_behaviour(outer)
    outer.write_text(outer.read_text().replace("half-way", "halfway"))
    assert load_behaviour(outer).states["sub"].machine_spec.sends() == {"halfway"}


def test_the_builder_names_the_python_line_at_fault():
    b = MachineBuilder("m").state("a", "count", ticks="many").start("a")
    with pytest.raises(ProgramError) as err:
        b.build()
    assert err.value.file == __file__ and err.value.field == "states.a.args.ticks"
    assert "parameter 'ticks' must be a whole number or nothing" in err.value.message
    with pytest.raises(ProgramError, match="a transition needs 'execute', 'terminate' or"):
        (MachineBuilder("m").state("a", "count").start("a")
         .on("a", "task-complete", execute=[]).build())


def test_diagrams_nest_and_render(tmp_path):
    import shutil

    from taskmatrix.mdm import PROGRAMS_DIR, render
    from taskmatrix.mdm.diagram import DiagramError

    spec = load_behaviour(PROGRAMS_DIR / "tidy_up.yaml")
    dot, mermaid = to_dot(spec), to_mermaid(spec)
    assert "subgraph cluster_m_move" in dot and "m_move_reach -> m_move_grasp" in dot
    assert "(machine pick_and_place, for each move in $moves)" in dot
    assert ('state "move (machine pick_and_place, for each move in $moves)" as m_move {'
            in mermaid)
    assert render(spec, tmp_path / "m.mmd").read_text() == mermaid
    with pytest.raises(DiagramError, match="a diagram is .dot, .mmd, .svg or .png"):
        render(spec, tmp_path / "m.txt")
    if shutil.which("dot") is None:
        assert not under_ci(), "CI installs Graphviz (scripts/ensure_chromium.sh): no dot"
        with pytest.raises(DiagramError, match="'dot' is not installed"):
            render(spec, tmp_path / "m.svg")
    else:
        assert "<svg" in render(spec, tmp_path / "m.svg").read_text()


def test_planning_started_is_heard_only_from_a_state_whose_task_plans():
    """A state waits for planning-started only if its task sends it: a reach plans, a grasp
    and a nested machine do not (a machine's states plan, not the machine)."""
    ok = (MachineBuilder("plans").state("r", "reach", target="ball")
          .state("f", "fixate", target="ball", duration=1.0)
          .start("r").on("r", "planning-started", execute="f").build())
    assert ok.messages_of("r") >= {"planning-started"}
    with pytest.raises(ProgramError, match="state 'g' never sends message 'planning-started' "
                                           r"\(task 'grasp' does not plan\); it sends "
                                           "task-complete, task-failed, force-quit"):
        (MachineBuilder("grasps").state("g", "grasp", object="ball")
         .state("f", "fixate", target="ball", duration=1.0)
         .start("g").on("g", "planning-started", execute="f").build())
    with pytest.raises(ProgramError, match=r"\(a machine does not plan: its states do\)"):
        (MachineBuilder("outer").state("m", machine=inner(), n=1)
         .state("f", "fixate", target="ball", duration=1.0)
         .start("m").on("m", "planning-started", execute="f").build())


def test_a_task_that_does_not_plan_may_not_say_planning_started(executor):
    class Sneaky(Count):
        plans = False

    with pytest.raises(ProgramError, match="sent planning-started, but its class does not "
                                           "say it plans"):
        executor.start(Sneaky(name="s", plans=True))
