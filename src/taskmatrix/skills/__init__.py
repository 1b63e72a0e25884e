"""The common skill set (paper §IV-B): typed interfaces here, implementations below.

``taskmatrix.skills.interfaces`` holds the Protocols task programs use,
``taskmatrix.skills.types`` their typed results, and ``taskmatrix.skills.pinocchio`` the
default implementation on Pinocchio and coal.
"""
