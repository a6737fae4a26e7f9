"""Kill an armrl command at every step, and see what the next commands find.

``python killer.py PRISTINE TARGET KILLED FOLLOW`` (KILLED: a JSON list of arguments;
FOLLOW: a JSON list of such lists).  For step = 1, 2, ... until the command completes:
TARGET is restored from the folder PRISTINE; a forked child runs ``armrl KILLED`` and
SIGKILLs itself at its step-th filesystem change (a rename, link, mkdir, unlink or tree
removal); then each FOLLOW command runs in a forked child.  Prints one JSON line per
step: the killed command's exit status, each follower's exit code and output, and the
entries of TARGET's parent folder afterwards.  (Forked from one process that imported
armrl once, as the pipeline's kill -9 tests kill a real process, but without paying
the imports at every step.)
"""

import json
import os
import shutil
import signal
import sys
import tempfile
from pathlib import Path

from armrl.cli import cli


def deadly(fn, calls: list[int], limit: int):
    def call(*args, **kwargs):
        calls[0] += 1
        if calls[0] == limit:
            os.kill(os.getpid(), signal.SIGKILL)
        return fn(*args, **kwargs)
    return call


def in_child(args: list[str], kill_at: int = 0) -> tuple[int, str]:
    """Run ``armrl args`` in a forked child; (exit code or -signal, its output)."""
    with tempfile.TemporaryFile() as out:
        pid = os.fork()
        if pid == 0:
            os.dup2(out.fileno(), 1)
            os.dup2(out.fileno(), 2)
            if kill_at:
                calls = [0]
                for module, name in ((os, "replace"), (os, "rename"), (os, "link"),
                                     (os, "mkdir"), (os, "unlink"), (shutil, "rmtree")):
                    setattr(module, name, deadly(getattr(module, name), calls, kill_at))
            try:
                cli.main(args, prog_name="armrl")
                code = 0
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else 1
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
            os._exit(code)
        _, status = os.waitpid(pid, 0)
        code = os.waitstatus_to_exitcode(status)
        out.seek(0)
        return code, out.read().decode()


def restore(pristine: Path, target: Path) -> None:
    shutil.rmtree(target.parent, ignore_errors=True)
    shutil.copytree(pristine, target)


def in_process(args: list[str]) -> None:
    with open(os.devnull, "w") as null:
        saved = sys.stdout, sys.stderr
        sys.stdout = sys.stderr = null
        try:
            cli.main(args, prog_name="armrl")
        except SystemExit:
            pass
        finally:
            sys.stdout, sys.stderr = saved


def main() -> None:
    pristine, target = Path(sys.argv[1]), Path(sys.argv[2])
    killed, follow = json.loads(sys.argv[3]), json.loads(sys.argv[4])
    for args in (killed, *follow):  # once here, so that the children import nothing more
        restore(pristine, target)
        in_process(args)
    step = 1
    while True:
        restore(pristine, target)
        code, _ = in_child(killed, kill_at=step)
        row = {"step": step, "code": code, "followers": []}
        if code == 0:
            print(json.dumps(row), flush=True)
            return
        row["followers"] = [in_child(args) for args in follow]
        row["entries"] = sorted(p.name for p in target.parent.iterdir())
        print(json.dumps(row), flush=True)
        step += 1


if __name__ == "__main__":
    main()
