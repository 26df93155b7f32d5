"""Run a YADE scene with YADE's own launcher, but without its network servers.

YADE's launcher (``/usr/bin/yade``), when run as a program, opens a telnet Python prompt
(localhost, port 9000 and up, with a cookie) and an XML-RPC information server on all interfaces
(port 21000 and up) before it runs the script. It starts them, and its interactive session, only
when it is the main program (``__name__ == "__main__"``). This module runs the launcher as an
imported module instead: it parses the same options (``-n -x -jN``, ``--nice``...), sets the
thread count and boots YADE exactly as before, and opens no socket; the scene is then run in the
launcher's namespace, as the launcher itself does (so ``O``, ``utils``... are there, and
``sys.argv`` is ``[script, *args]``). Same libraries, same threads: ``-j1`` runs stay
bit-for-bit the same.

Usage (what :func:`yade_cases.launcher.yade_command` and ``scripts/yade-headless`` build)::

    python -P -m yade_cases.headless "$(command -v yade)" -n -x -j1 SCENE.py [args...]

(``-P``: the working folder does not go on ``sys.path``, as with ``yade`` itself, so that a file
there cannot shadow a module.)

Exit status: the scene's ``sys.exit`` code; 1 when it raises (the traceback on stderr), as
``yade -x`` does. There is no prompt: it exits when the scene ends, ``-x`` or not.

``--nice N`` (which yade-batch passes, 10 by default) is applied here: Debian's launcher of
2023.02a parses the option but never lowers the priority, so the jobs ran at nice 0.
"""
from __future__ import annotations

import builtins
import os
import sys
import traceback
import types


def main(argv: list[str]) -> int:
    """Boot YADE from the launcher ``argv[0]`` with the options ``argv[1:]``, run the scene."""
    if len(argv) < 2:
        print("usage: python -m yade_cases.headless YADE_LAUNCHER [yade options] SCENE.py [args...]", file=sys.stderr)
        return 2
    sys.argv = list(argv)
    # The scene runs in the namespace of a module that is __main__ (YADE's PyRunner commands are
    # evaluated there), filled by the launcher; while the launcher runs, the module bears another
    # name, so that it boots YADE but starts neither servers nor a session.
    main_module = types.ModuleType("yade_headless")
    main_module.__file__ = argv[0]
    main_module.__builtins__ = builtins  # a module, as in __main__ (YADE sets labels on it)
    sys.modules["__main__"] = main_module
    namespace = main_module.__dict__
    with open(argv[0]) as f:
        exec(compile(f.read(), argv[0], "exec"), namespace)  # noqa: S102 -- YADE's own launcher
    script = sys.argv[0] if sys.argv else None  # the launcher has set sys.argv to [script, *args]
    if not script or not script.endswith(".py"):
        print(f"headless: no scene script (.py) among {argv[1:]}", file=sys.stderr)
        return 2
    opts = namespace.get("opts")
    if getattr(opts, "nice", None):
        os.nice(opts.nice)
    namespace["__name__"] = "__main__"
    sys.stderr.write(f"Running script {script}\n")
    try:
        with open(script) as f:
            code = compile(f.read(), script, "exec")
        exec(code, namespace)  # noqa: S102 -- the scene itself, as YADE's launcher runs it
    except Exception:  # noqa: BLE001 -- as yade -x: the traceback, then exit 1
        traceback.print_exc()
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
