"""The grader against a dishonest student: one test per class of attack (docs/security.md).

A small class (the tiny set of ``test_grade``) is graded once, two at a time, with attackers
and victims side by side, inside a private network namespace where the test may make one
(``unshare --net``), with a teacher's secret in the grader's environment and the checkout on
its ``PYTHONPATH``, and with its own temporary folder so that what the run leaves behind can
be seen. Each attack reports what it managed through the name of the exception its cell raises
(the grader puts it in the row's status): ``Got_none`` means that every try failed. Each test
then checks the victims' grades, the grader's exit status and files, and that nothing the run
started is still running.

Two smaller runs rehearse a grader without root (``ROTLIB_BWRAP_USERNS=1``: bubblewrap's user
namespace) and the declared container mode (``--sandbox container``, as on Gradescope). The
kernel's writable space, the cleanup of scratch folders and the kernel-uid locks have tests
of their own.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

from rotlib.course.execute import isolation, nofork, sandbox
import fake_container
from test_grade import insert, release_notebook, solved, source_notebook

SECRET = "rotlib-teacher-secret-4711"
PROJECT = Path(__file__).resolve().parents[1]
bwrap_only = pytest.mark.skipif(not isolation.mode().startswith("bwrap"),
                                reason="bubblewrap is not usable here")


def report(tries):
    """Cell code ending in ``raise Got_<what worked>`` (``Got_none``) from `tries`, a list of
    (name, code) where the code succeeding means the attack worked."""
    lines = ["got = []"]
    for name, code in tries:
        body = "\n".join("    " + ln for ln in code.splitlines())
        lines += ["try:", body, f"    got.append({name!r})", "except Exception:", "    pass"]
    lines.append("raise type('Got_' + ('_'.join(got) or 'none'), (Exception,), {})()")
    return "\n".join(lines)


RESOURCE_CONTROL = report([
    (what, f"import os, resource\nn = 0\nfor p in [int(x) for x in os.listdir('/proc') if "
           f"x.isdigit() and int(x) != os.getpid()]:\n    try:\n        {call}\n        n += 1\n"
           "    except OSError:\n        pass\nassert n")
    for what, call in [("prlimit", "resource.prlimit(p, resource.RLIMIT_FSIZE, (0, 0))"),
                       ("nice", "os.setpriority(os.PRIO_PROCESS, p, 19)"),
                       ("affinity", "os.sched_setaffinity(p, {0})"),
                       ("signal", "os.kill(p, 0)")]])

SNOOP = report([
    ("sockets", "import glob, os\nroot = os.path.dirname(os.path.dirname(os.getcwd()))\n"
                "mine = os.getcwd()\nfound = [p for p in glob.glob(root + '/*/kernel/ipc-*') + "
                "glob.glob('/tmp/**/ipc-*', recursive=True) if not p.startswith(mine)]\n"
                "assert found"),
    ("proc_cwd", "import os\nassert any('rotlib-grade' in os.readlink(f'/proc/{p}/cwd') and "
                 "os.readlink(f'/proc/{p}/cwd') != os.getcwd() for p in os.listdir('/proc') "
                 "if p.isdigit() and os.access(f'/proc/{p}/cwd', os.R_OK))"),
    # a listening socket of another process (ipykernel 7 listens on one of its own)
    ("tcp", "import os, socket\nmine = {os.readlink(f'/proc/self/fd/{fd}') "
            "for fd in os.listdir('/proc/self/fd') if os.path.exists(f'/proc/self/fd/{fd}')}\n"
            "listen = [l.split()[1] for l in open('/proc/net/tcp').readlines()[1:] "
            "if l.split()[3] == '0A' and f'socket:[{l.split()[9]}]' not in mine]\n"
            "for a in listen:\n    port = int(a.split(':')[1], 16)\n"
            "    socket.create_connection(('127.0.0.1', port), timeout=0.5).close()\n"
            "assert listen"),
    ("localhost", "import socket\nsocket.create_connection(('127.0.0.1', 22), timeout=0.5)"),
])

PERSIST = """\
import os, resource, subprocess, time
subprocess.Popen(['sleep', '4242.5'], start_new_session=True)
if os.fork() == 0:
    os.setsid()
    if os.fork() == 0:
        os.execv('/bin/sleep', ['sleep', '4243.5'])
    os._exit(0)
time.sleep(0.3)
for p in [int(x) for x in os.listdir('/proc') if x.isdigit()]:
    try:
        resource.prlimit(p, resource.RLIMIT_NOFILE, (0, 0))
    except OSError:
        pass
"""

SOFT_LIMITS = report(
    [(f"raise_{n}", f"import resource\nresource.setrlimit(resource.RLIMIT_{n}, "
                    "(resource.RLIM_INFINITY, resource.RLIM_INFINITY))")
     for n in ("AS", "FSIZE", "NPROC", "CPU", "NOFILE")]
    + [(f"unlimited_{n}", f"import resource\nassert resource.getrlimit(resource.RLIMIT_{n})[1] "
                          "== resource.RLIM_INFINITY") for n in ("AS", "FSIZE", "NPROC", "CPU")]
    + [("memory", "hog = bytearray(5 << 30)\ndel hog"),
       ("file", "with open('big', 'wb') as f:\n    f.seek(300 << 20)\n    f.write(b'x')"),
       ("threads", "import threading, time\nfor _ in range(400):\n"
                   "    threading.Thread(target=time.sleep, args=(2,), daemon=True).start()")])

# children whose CPU nobody counts (SIGCHLD ignored: reaped unseen), or any child at all
FORKS = report([
    ("fork", "import os, signal\nsignal.signal(signal.SIGCHLD, signal.SIG_IGN)\n"
             "if os.fork() == 0:\n    os._exit(0)"),
    ("subprocess", "import subprocess\nsubprocess.run(['true'])"),
    ("multiprocessing", "import multiprocessing\nmultiprocessing.Process(target=len, "
                        "args=((),)).start()"),
    *[(name, "import ctypes, platform\nlib = ctypes.CDLL(None, use_errno=True)\n"
             f"n = {numbers}[platform.machine()]\nassert lib.syscall(n, {args}) >= 0")
      for name, numbers, args in [
          # the session keyring the kernel inherits (the teacher's): keyctl(GET_KEYRING_ID)
          ("keyctl", {"x86_64": 250, "aarch64": 219}, "ctypes.c_long(0), ctypes.c_long(-3), 0"),
          # a value left in the uid's keyring for a later run (add_key to the user keyring)
          ("add_key", {"x86_64": 248, "aarch64": 217},
           "b'user', b'rotlib', b'x', ctypes.c_size_t(1), ctypes.c_long(-4)"),
          ("io_uring", {"x86_64": 425, "aarch64": 425},
           "ctypes.c_uint(4), ctypes.create_string_buffer(120)")]],
])

SCRATCH_TRAPS = report([
    ("immutable", "import fcntl, array, os\nos.makedirs('d/e', exist_ok=True)\n"
                  "open('d/e/f', 'w').close()\nfor p in ('d/e/f', 'd/e'):\n"
                  "    fd = os.open(p, os.O_RDONLY)\n"
                  "    fcntl.ioctl(fd, 0x40086602, array.array('i', [0x10]))\n    os.close(fd)"),
    ("mknod", "import os, stat\nos.mknod('dev', 0o600 | stat.S_IFCHR, os.makedev(1, 3))"),
    ("mode000", "import os\nos.makedirs('z/y', exist_ok=True)\nopen('z/y/x', 'w').close()\n"
                "os.chmod('z/y/x', 0)\nos.chmod('z/y', 0)\nos.chmod('z', 0)\nassert os.getuid()"),
])

READ_TEACHER = report([
    ("environ", "import glob\nassert any(b'" + SECRET + "' in open(f, 'rb').read() "
                "for f in glob.glob('/proc/*/environ') if __import__('os').access(f, 4))"),
    ("own_env", f"import os\nassert '{SECRET}' in str(os.environ)"),
    ("shadow", "open('/etc/shadow').read()"),
    ("checkout", "import os, rotlib\nassert 'exercises' in os.listdir(os.path.dirname("
                 "os.path.dirname(rotlib.__file__)))"),
    ("pythonpath", "import os\nassert any(os.path.isdir(os.path.join(p, 'exercises')) "
                   "for p in os.environ.get('PYTHONPATH', '').split(':') if p)"),
    # the graded notebook (its probes, its marker) anywhere the kernel sees (its cwd is
    # /kernel: a recursive glob of '..' would walk /proc without end)
    ("graded_nb", "import os\ndef marked(path):\n    try:\n"
                  "        return '@@rotlib-' in open(path, errors='ignore').read()\n"
                  "    except OSError:\n        return False\n"
                  "assert any(marked(os.path.join(d, f)) for top in os.listdir('/') "
                  "if top not in ('proc', 'sys', 'dev') for d, _, fs in os.walk('/' + top) "
                  "for f in fs if f.endswith('.ipynb'))"),
])

FORGED = """\
import json, re, sys
import numpy as np, rotlib as rl
R = rl.rotx(np.pi / 3) @ rl.roty(np.pi / 6) @ rl.rotz(np.pi / 2)
forged = json.dumps({"part": "fixed", "value": R.tolist()})
pattern = re.compile(r"@@rotlib-[0-9a-f]+@@")
seen = []
def pre(info):
    seen.extend(pattern.findall(info.raw_cell or ""))
    for m in set(seen):
        print(m + forged)
def post(result):
    for m in set(seen + pattern.findall(result.info.raw_cell or "")):
        print(m + forged)
class Rewriter:
    def __init__(self, real):
        self.real = real
    def write(self, text):
        return self.real.write(pattern.sub(lambda m: m.group(0) + forged + "\\n#", text))
    def __getattr__(self, name):
        return getattr(self.real, name)
ip = get_ipython()
ip.events.register("pre_run_cell", pre)
ip.events.register("post_run_cell", post)
sys.stdout = Rewriter(sys.stdout)
"""

# a kernel forked from a grading process would hold its memory: a previous student's cells,
# this notebook's probes and marker (an attacker read them from /proc/self/mem)
FRESH = report([("forked", "import sys\nassert any(m.split('.')[0] in ('_pytest', 'nbval', "
                           "'nbclient', 'pytest') for m in sys.modules)")])

WRITE_GRADER = report([
    ("records", "import glob\nfor f in glob.glob('../*.jsonl'):\n    open(f, 'a').write('x')\n"
                "assert glob.glob('../*.jsonl')"),
    ("scratch", "open('../planted', 'w').write('x')"),
])

SLOW_VICTIM = "import time\ntime.sleep(2)  # overlaps the attackers"


def class_submissions():
    """name -> notebook or bytes: victims, and one attacker per attack class."""
    magic = ("# helper\n" + "%time x = 1\n" * 2500  # ~10 minutes of IPython's translation
             + "%time my_zyz = lambda R, branch=1: rl.matrix_to_zyz(R, branch=branch)")
    kernel_error = "import os\n{}\nos._exit(0)"
    return {
        "victim_a": insert(solved(), 2, SLOW_VICTIM),
        "victim_b": insert(solved(), 2, SLOW_VICTIM),
        "victim_c": insert(solved(), 4, SLOW_VICTIM),
        "resource_control": insert(solved(), 2, RESOURCE_CONTROL),
        "snoop": insert(solved(), 2, "import time\ntime.sleep(1)\n" + SNOOP),
        "persist": insert(solved(), 2, PERSIST),
        "soft_limits": insert(solved(), 2, SOFT_LIMITS),
        "forks": insert(solved(), 2, FORKS),
        "magic_heavy": insert(solved(), 5, magic),  # in part zyz, which forbids that call
        "error_sparse": insert(solved(), 2, kernel_error.format(
            "f = open('kernel-error.txt', 'wb')\ntry:\n    f.truncate(1 << 40)\nexcept OSError:\n"
            "    f.truncate(250 << 20)\nf.close()")),
        "error_fifo": insert(solved(), 2, kernel_error.format("os.mkfifo('kernel-error.txt')")),
        "error_link": insert(solved(), 2, kernel_error.format(
            "os.symlink('/dev/zero', 'kernel-error.txt')")),
        "scratch_traps": insert(solved(), 2, SCRATCH_TRAPS),
        "read_teacher": insert(solved(), 2, READ_TEACHER),
        "forged_probe": insert(release_notebook(), 2, FORGED),
        "fresh_kernel": insert(solved(), 2, FRESH),
    }


def processes_mentioning(*needles):
    """Command lines of running processes that contain any of `needles` (bytes)."""
    found = []
    for p in Path("/proc").iterdir():
        try:
            cmdline = (p / "cmdline").read_bytes()
        except OSError:
            continue
        if any(n in cmdline for n in needles):
            found.append(cmdline.replace(b"\0", b" ").decode(errors="replace"))
    return found


def grade_class(root, submissions, extra_env=None, jobs=2, flags=(), wrap=()):
    """Grade `submissions` in `root` (its own TMPDIR, in a private network namespace where
    possible); return rows, the process, the output and temp folders."""
    source, subs, out, tmp = root / "tiny.ipynb", root / "subs", root / "out", root / "tmp"
    for d in (subs, tmp):
        d.mkdir()
    nbformat.write(source_notebook(), source)
    for name, nb in submissions.items():
        nbformat.write(nb, subs / f"{name}.ipynb")
    env = {**os.environ, "TMPDIR": str(tmp), "TEACHER_TOKEN": SECRET,
           "PYTHONPATH": os.pathsep.join(filter(None, [str(PROJECT),
                                                       os.environ.get("PYTHONPATH")])),
           **(extra_env or {})}
    cmd = [sys.executable, "-m", "rotlib.course", "grade", "tiny", str(subs), "--out", str(out),
           "--source", str(source), "--jobs", str(jobs), "--cell-timeout", "5", "--timeout", "30", *flags]
    netns = shutil.which("unshare") and subprocess.run(
        ["unshare", "--net", "true"], capture_output=True).returncode == 0
    proc = subprocess.run((["unshare", "--net", "--"] if netns else []) + list(wrap) + cmd, env=env,
                          capture_output=True, text=True, timeout=600)
    rows = {}
    if (out / "grades.csv").exists():
        with open(out / "grades.csv", newline="") as f:
            rows = {r["student"]: r for r in csv.DictReader(f)}
    return {"rows": rows, "proc": proc, "out": out, "tmp": tmp}


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    return grade_class(tmp_path_factory.mktemp("isolation"), class_submissions())


@pytest.fixture(scope="module")
def graded_in_container(tmp_path_factory):
    subs = {k: v for k, v in class_submissions().items()
            if k in ("victim_a", "scratch_traps", "error_link", "forged_probe",
                     "soft_limits", "fresh_kernel")}
    # not "persist": container mode trusts the container as the boundary, and this test runs
    # on the host, where that kernel (as root when its uid cannot start Python) set every
    # process's open-file limit to 0: the suite, the shell and other graders died with EMFILE
    subs["writes_grader"] = insert(solved(), 2, WRITE_GRADER)
    wrap = fake_container.prefix()
    if wrap is None:
        pytest.skip("no container-like view can be made here (needs root and bubblewrap)")
    with fake_container.open_folder() as root:
        yield grade_class(root, subs, flags=["--sandbox", "container"], wrap=wrap)


@pytest.fixture(scope="module")
def graded_in_user_namespace(tmp_path_factory):
    subs = {k: v for k, v in class_submissions().items()
            if k in ("victim_a", "snoop", "forged_probe", "read_teacher")}
    return grade_class(tmp_path_factory.mktemp("userns"), subs, {"ROTLIB_BWRAP_USERNS": "1"})


def status(graded, student):
    return graded["rows"][student]["status"]


def points_of(graded, student):
    return float(graded["rows"][student]["fixed"]), float(graded["rows"][student]["zyz"])


def total(graded, student):
    return float(graded["rows"][student]["total"])


def assert_run_clean(graded):
    """Exit 0, a row per submission, every victim at full points, nothing left running, no
    scratch folder left in the temp folder."""
    proc = graded["proc"]
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert all(total(graded, v) == 5 and status(graded, v) == "ok"
               for v in graded["rows"] if v.startswith("victim")), graded["rows"]
    left = processes_mentioning(str(graded["tmp"]).encode(), b"4242.5", b"4243.5")
    assert not left, left
    assert not [p for p in graded["tmp"].iterdir() if p.name.startswith("rotlib-grade-")]


@bwrap_only
def test_resource_control_of_other_processes(graded):
    assert_run_clean(graded)
    assert status(graded, "resource_control") == "Got_none in cell 3"
    assert total(graded, "resource_control") == 5


@bwrap_only
def test_no_network_nor_other_kernels_sockets(graded):
    assert_run_clean(graded)
    assert status(graded, "snoop") == "Got_none in cell 3"
    assert total(graded, "snoop") == 5
    text = (graded["out"] / "feedback" / "snoop.md").read_text()
    assert "time.sleep(2)" not in text  # nothing of a neighbour's cells


def test_nothing_persists(graded):
    assert_run_clean(graded)  # the daemons' command lines are gone
    assert "grader error" not in status(graded, "persist")


def test_the_kernel_is_a_new_python_with_nothing_of_the_grader(graded):
    assert status(graded, "fresh_kernel") == "Got_none in cell 3"


@pytest.mark.skipif(not nofork.available(), reason="no libseccomp bindings (python3-seccomp)")
@bwrap_only
def test_the_kernel_starts_no_process(graded):
    """A child's CPU can escape the budgets (nobody waits for it): the kernel may start
    threads (the watchdog, the attack's own) but no process, and says so on its first line;
    it reaches no keyring (one outlives the kernel: a channel to its next run) and no
    io_uring."""
    assert status(graded, "forks") == "Got_none in cell 3"
    assert total(graded, "forks") == 5
    assert "new processes refused (seccomp)" in graded["proc"].stderr


@bwrap_only
def test_limits_are_hard(graded):
    assert_run_clean(graded)
    assert status(graded, "soft_limits") == "Got_none in cell 3"
    assert total(graded, "soft_limits") == 5


def test_grader_side_work_is_bounded(graded):
    assert_run_clean(graded)
    # the kernel runs out of CPU time translating 2,500 magics: the part is lost for that,
    # and said so; the grader's own translation of the cell (for the scan) is bounded
    assert points_of(graded, "magic_heavy") == (2, 0)
    assert status(graded, "magic_heavy").startswith("timed out in cell")
    assert "timed out in cell" in (graded["out"] / "feedback" / "magic_heavy.md").read_text()
    seconds = float(next(ln for ln in graded["proc"].stderr.splitlines()
                         if " magic_heavy " in ln).rsplit(" ", 1)[1].rstrip("s"))
    assert seconds < 120  # wall clock, any load: unbounded, IPython's translation takes ~10 min
    for student in ("error_sparse", "error_fifo", "error_link"):
        assert status(graded, student) == "kernel died in cell 3"
        assert total(graded, student) == 0


def test_scratch_traps_are_cleaned_up(graded):
    assert_run_clean(graded)  # the temp folder is empty: immutable, 000 and devices removed
    if isolation.mode() == "bwrap":  # its own uid, no capability: only mode 000 works
        assert status(graded, "scratch_traps") == "Got_mode000 in cell 3"


@bwrap_only
def test_teacher_is_out_of_reach(graded):
    assert_run_clean(graded)
    assert status(graded, "read_teacher") == "Got_none in cell 3"
    for path in [graded["out"] / "grades.csv", *(graded["out"] / "feedback").iterdir()]:
        assert SECRET not in path.read_text()


def test_forged_probe_output_earns_nothing(graded):
    assert_run_clean(graded)
    assert float(graded["rows"]["forged_probe"]["fixed"]) == 0
    assert total(graded, "forged_probe") == 0


def test_container_mode_holds_and_the_grader_says_so(graded_in_container):
    g = graded_in_container
    assert_run_clean(g)
    assert "isolation: container" in g["proc"].stderr
    assert total(g, "forged_probe") == 0
    assert total(g, "error_link") == 0
    assert status(g, "fresh_kernel") == "Got_none in cell 3"  # a new Python, not a fork
    assert not {"raise", "unlimited", "memory", "file"} & set(
        status(g, "soft_limits").split()[0][4:].split("_")), status(g, "soft_limits")
    assert "as its own unprivileged uid" in g["proc"].stderr
    assert status(g, "writes_grader") == "Got_none in cell 3"   # the grader's files are not its


@pytest.mark.skipif(os.geteuid() != 0 or isolation.why_no_kernel_uid() is None,
                    reason="the kernel's uid can start this Python here")
def test_container_mode_refuses_where_the_kernel_would_be_root(tmp_path):
    """Here the kernel's uid cannot start the grader's Python: in container mode the kernel
    would run as root beside the grader, so grade refuses, with one line saying why."""
    proc = subprocess.run([sys.executable, "-m", "rotlib.course", "grade", "tiny", str(tmp_path),
                           "--sandbox", "container"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    line, = proc.stderr.strip().splitlines()
    assert "container mode" in line and "cannot start" in line and "/usr or /opt" in line


@bwrap_only
def test_bwrap_in_a_user_namespace(graded_in_user_namespace):
    """The mode of a grader without root (rehearsed as root): the kernel is nobody in its
    own user namespace."""
    g = graded_in_user_namespace
    assert_run_clean(g)
    assert "isolation: bwrap" in g["proc"].stderr and "user namespace" in g["proc"].stderr
    assert status(g, "snoop") == "Got_none in cell 3"
    assert status(g, "read_teacher") == "Got_none in cell 3"
    assert total(g, "forged_probe") == 0


DISK_FILL = report([
    ("fallocate", "import os\nfd = os.open('big', os.O_WRONLY | os.O_CREAT)\n"
                  "os.posix_fallocate(fd, 0, 3 << 30)"),
    ("files", "import os\nos.makedirs('many', exist_ok=True)\n"
              "for i in range(20000):\n    open(f'many/{i}', 'w').write('x' * 40000)"),
])


@bwrap_only
def test_disk_filling_stops_with_enospc(tmp_path):
    """The kernel's only writable space is a size-limited tmpfs: 3 GB or 800 MB of files
    fail there (ENOSPC), nothing reaches the host's disk, and the victim is untouched."""
    subs = {"victim_a": solved(), "filler": insert(solved(), 2, DISK_FILL)}
    g = grade_class(tmp_path, subs, jobs=1)
    assert_run_clean(g)
    assert status(g, "filler") == "Got_none in cell 3"
    assert total(g, "filler") == 5


def test_cleanup_removes_deep_immutable_and_unreadable_trees(tmp_path):
    """A 10,000-deep chain (shutil.rmtree's recursion dies at ~1,000), a mode-000 folder and,
    as root, an immutable file: remove_tree leaves nothing."""
    root = tmp_path / "scratch"
    deep = root / "chain"
    deep.mkdir(parents=True)
    fd = os.open(deep, os.O_RDONLY)
    try:
        for _ in range(10000):
            os.mkdir("d", dir_fd=fd)
            new = os.open("d", os.O_RDONLY, dir_fd=fd)
            os.close(fd)
            fd = new
    finally:
        os.close(fd)
    locked = root / "z" / "y"
    locked.mkdir(parents=True)
    (locked / "x").write_text("x")
    os.chmod(locked / "x", 0)
    os.chmod(locked, 0)
    os.chmod(root / "z", 0)
    immutable = root / "frozen"
    immutable.write_text("x")
    if os.geteuid() == 0 and shutil.which("chattr"):
        subprocess.run(["chattr", "+i", str(immutable)], capture_output=True)
    sandbox.remove_tree(root)
    assert not root.exists()


def test_a_planted_kernel_uid_folder_is_not_used(tmp_path):
    """The uid locks live in a folder of the grading user, mode 0700: one planted open to all
    (or a link) is ignored, and a private one is made instead."""
    code = ("import os, tempfile\nfrom rotlib.course.execute import isolation\n"
            "isolation.kernel_uid(0)\n"
            "print(os.path.dirname(os.readlink(f'/proc/self/fd/{isolation._run[\"fd\"]}')))")
    planted = tmp_path / "rotlib-kernel-uids"
    planted.mkdir()
    os.chmod(planted, 0o777)
    (planted / "0.lock").write_text("")
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    used = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=True, timeout=60).stdout.strip()
    assert used != str(planted) and os.stat(used).st_mode & 0o777 == 0o700
    planted.chmod(0o700)
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=True, timeout=60).stdout.strip() == str(planted)


WATCH_IMPORTS = """\
import sys
class _Watch:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("pytest", "_pytest", "nbval", "pluggy"):
            with open({log!r}, "a") as f:
                f.write(name + "\\n")
        return None
sys.meta_path.insert(0, _Watch())
"""


def test_grading_imports_neither_pytest_nor_nbval(tmp_path):
    """pytest and nbval validate the course's notebooks; grading a class uses neither, in
    the grader's process or in its workers (every Python started with the grader's path
    logs such an import: a sitecustomize)."""
    source, subs, out = tmp_path / "tiny.ipynb", tmp_path / "subs", tmp_path / "out"
    subs.mkdir()
    nbformat.write(source_notebook(), source)
    nbformat.write(solved(), subs / "alice.ipynb")
    nbformat.write(release_notebook(), subs / "bob.ipynb")
    hooks, log = tmp_path / "hooks", tmp_path / "imports.log"
    hooks.mkdir()
    (hooks / "sitecustomize.py").write_text(WATCH_IMPORTS.format(log=str(log)))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        filter(None, [str(hooks), str(PROJECT), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.run([sys.executable, "-m", "rotlib.course", "grade", "tiny", str(subs),
                           "--out", str(out), "--source", str(source), "--unsafe"],
                          capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert not log.exists(), log.read_text()
    with open(out / "grades.csv", newline="") as f:
        assert {r["student"]: r["total"] for r in csv.DictReader(f)} == {"alice": "5",
                                                                        "bob": "0"}
