"""Seeing what the robot does: the live viewer, the HTML replay, and pictures of a run.

A top layer, like the command line: nothing below it (tasks, conditions, machines, the
runtime) imports it.

- :mod:`~taskmatrix.viz.playback`: a trace directory made ready to draw;
- :mod:`~taskmatrix.viz.viewer`: the live web viewer (viser), with a time slider;
- :mod:`~taskmatrix.viz.replay`: the self-contained HTML replay (three.js, Pinocchio's poses);
- :mod:`~taskmatrix.viz.report`: timeline, joint plots, machine diagram and key frames;
- :mod:`~taskmatrix.viz.cli`: the ``view`` and ``report`` commands.
"""
