"""A real Slurm on this machine for the tests of label `cluster`: munged, one slurmctld and
two slurmd (nodes n1 and n2 on 127.0.0.1, Debian's slurm-wlm allows several on one machine),
everything under a temporary state folder with free ports of its own, so two such tests may
run side by side. Stops exactly the processes it started (also when the test fails).
Facts it relies on: docs/cluster.md ("The tests").

    from slurm_cluster import slurm
    with slurm(work) as s:
        job = s.sbatch("--array=0-3", "script.sh")
        state = s.wait(job, timeout=300)

Skips (harness.skip, exit 77, the reason printed) only when not root, when slurm-wlm or
munge is not installed, or when the daemons do not start (their log's tail printed).
"""
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

from harness import INSTALL_HINT, skip, tail

TOOLS = ["munged", "mungekey", "slurmctld", "slurmd", "sbatch", "srun", "scontrol", "sinfo", "scancel"]
ENDED = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL", "DEADLINE", "PREEMPTED"}


def die_with_parent():
    """In a daemon before exec: SIGTERM when this test's process ends, even by SIGKILL (ctest's
    timeout), so that no daemon outlives the test (Linux prctl PR_SET_PDEATHSIG)."""
    import ctypes
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM, 0, 0, 0)


def free_ports(n):
    """n TCP ports that nothing listens on now (bound and released)."""
    socks = []
    for _ in range(n):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


class slurm:
    def __init__(self, work, nodes=2):
        self.work = os.path.abspath(work)
        self.dir = None  # the state folder: a fresh one under the temporary folder (a short socket path)
        self.nodes = [f"n{i + 1}" for i in range(nodes)]
        self.procs = []  # (name, Popen), in start order
        self.pending = set()  # jobs submitted and not seen ended (scancel'ed on stop)

    # -- start and stop ---------------------------------------------------------------------
    def __enter__(self):
        if os.geteuid() != 0:
            skip("the cluster tests start munged, slurmctld and slurmd as root (SlurmUser=root): run them as root")
        missing = [t for t in TOOLS if shutil.which(t) is None]
        if missing:
            skip(f"{', '.join(missing)} not installed (Debian packages slurm-wlm and munge): {INSTALL_HINT}")
        # ctest's TIMEOUT ends a test with SIGTERM: stop the daemons then too.
        signal.signal(signal.SIGTERM, lambda *_: sys.exit("slurm: SIGTERM, stopping the daemons"))
        try:
            self._start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc):
        self.stop()
        return False

    def _spawn(self, name, *argv):
        log = open(os.path.join(self.dir, name + ".out"), "w")
        self.procs.append((name, subprocess.Popen(list(argv), stdout=log, stderr=subprocess.STDOUT, env=self.env(),
                                                  preexec_fn=die_with_parent)))

    def _start(self):
        self.dir = tempfile.mkdtemp(prefix="armada-slurm-")
        print(f"slurm: state folder {self.dir} (its daemons' logs are copied to {self.work}/slurm-logs)", flush=True)
        # munged refuses a socket whose parent folders others cannot search (mkdtemp makes 700).
        os.chmod(self.dir, 0o755)
        key, sock = os.path.join(self.dir, "munge.key"), os.path.join(self.dir, "munge.socket")
        r = subprocess.run(["mungekey", "-c", "-k", key], capture_output=True, text=True)
        if r.returncode != 0:
            skip(f"mungekey -c cannot make a key: {r.stderr.strip()}")
        self._spawn("munged", "munged", "-F", "--key-file", key, "--socket", sock, "--pid-file", os.path.join(self.dir, "munged.pid"),
                    "--log-file", os.path.join(self.dir, "munged.log"), "--seed-file", os.path.join(self.dir, "munged.seed"))
        if not self._until(lambda: os.path.exists(sock), 20):
            self._skip_daemon("munged")
        ctld_port, *node_ports = free_ports(1 + len(self.nodes))
        p = lambda name: os.path.join(self.dir, name)  # noqa: E731
        self.conf = p("slurm.conf")
        with open(self.conf, "w") as f:
            f.write(f"""# armada tests: one machine, {len(self.nodes)} nodes (tests/support/slurm_cluster.py)
ClusterName=armada{ctld_port}
SlurmctldHost=localhost
SlurmctldPort={ctld_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={sock}
StateSaveLocation={p("state")}
SlurmdSpoolDir={p("spool-%n")}
SlurmctldPidFile={p("slurmctld.pid")}
SlurmdPidFile={p("slurmd-%n.pid")}
SlurmctldLogFile={p("slurmctld.log")}
SlurmdLogFile={p("slurmd-%n.log")}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
MailProg=/bin/true
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
""")
            for n, port in zip(self.nodes, node_ports):
                f.write(f"NodeName={n} NodeHostname=localhost NodeAddr=127.0.0.1 Port={port} CPUs=1 State=UNKNOWN\n")
            f.write(f"PartitionName=test Nodes={','.join(self.nodes)} Default=YES MaxTime=INFINITE State=UP\n")
        os.makedirs(p("state"))
        self._spawn("slurmctld", "slurmctld", "-D", "-f", self.conf)
        for n in self.nodes:
            self._spawn("slurmd-" + n, "slurmd", "-D", "-f", self.conf, "-N", n)

        def idle():
            r = subprocess.run(["sinfo", "-h", "-N", "-o", "%N %T"], capture_output=True, text=True, env=self.env())
            states = dict(line.split() for line in r.stdout.splitlines() if len(line.split()) == 2)
            return r.returncode == 0 and all(states.get(n, "").startswith("idle") for n in self.nodes)

        if not self._until(idle, 60):
            dead = [name for name, pr in self.procs if pr.poll() is not None]
            self._skip_daemon(dead[0] if dead else "slurmctld")

        print(f"slurm: slurmctld and {len(self.nodes)} slurmd idle under {self.dir}", flush=True)

    def _until(self, cond, timeout):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if cond():
                return True
            if any(pr.poll() is not None for _, pr in self.procs):
                return False
            time.sleep(0.1)
        return False

    def _skip_daemon(self, name):
        logs = ""
        for f in (name + ".out", name + ".log"):
            if os.path.exists(os.path.join(self.dir, f)):
                logs += f"\n--- {f}:\n" + tail(open(os.path.join(self.dir, f)).read(), 1200)
        self.stop()
        skip(f"{name} did not start (exited or not ready in time){logs}")

    def stop(self):
        """scancels the jobs not seen ended, then stops the daemons it started (slurmd,
        slurmctld, munged): SIGTERM, SIGKILL after 15 s."""
        if self.pending and any(n == "slurmctld" and pr.poll() is None for n, pr in self.procs):
            subprocess.run(["scancel", *sorted(self.pending)], capture_output=True, env=self.env())
            self.pending.clear()
        for _, pr in reversed(self.procs):
            if pr.poll() is None:
                pr.terminate()
                try:
                    pr.wait(15)
                except subprocess.TimeoutExpired:
                    pr.kill()
                    pr.wait()
        self.procs = []
        if self.dir and os.path.isdir(self.dir):
            logs = os.path.join(self.work, "slurm-logs")
            os.makedirs(logs, exist_ok=True)
            for f in os.listdir(self.dir):
                if f.endswith((".log", ".out", ".conf")):
                    shutil.copy(os.path.join(self.dir, f), logs)
            shutil.rmtree(self.dir, ignore_errors=True)
            self.dir = None

    # -- clients ----------------------------------------------------------------------------
    def env(self, extra=None):
        e = dict(os.environ)
        if hasattr(self, "conf"):
            e["SLURM_CONF"] = self.conf
        e.update(extra or {})
        return e

    def sbatch(self, *args, env=None):
        """sbatch --parsable ARGS...: the job id (dies through the caller's check if it fails)."""
        r = subprocess.run(["sbatch", "--parsable", *args], capture_output=True, text=True, env=self.env(env), timeout=60)
        if r.returncode != 0:
            raise RuntimeError(f"sbatch {' '.join(args)} exits {r.returncode}: {r.stderr.strip()}")
        job = r.stdout.strip().split(";")[0]
        self.pending.add(job)
        return job

    def states(self, job):
        """The states of a job's tasks (one for a plain job, one per array task)."""
        r = subprocess.run(["scontrol", "-o", "show", "job", job], capture_output=True, text=True, env=self.env())
        out = {}
        for line in r.stdout.splitlines():
            f = dict(kv.split("=", 1) for kv in line.split() if "=" in kv)
            out[f.get("ArrayTaskId", f.get("JobId"))] = (f.get("JobState"), f.get("Reason"))
        return out

    def wait(self, job, timeout):
        """Waits until every task of `job` ended (a hang guard, not a speed test) and returns
        its states; a job left PENDING with DependencyNeverSatisfied counts as ended (its
        dependency failed) and is scancel'ed."""
        deadline, st = time.time() + timeout, {}
        while time.time() < deadline:
            st = self.states(job)
            never = [k for k, (s, why) in st.items() if s == "PENDING" and why == "DependencyNeverSatisfied"]
            if never:
                subprocess.run(["scancel", job], capture_output=True, env=self.env())
                self.pending.discard(job)
                return {k: ("DependencyNeverSatisfied" if k in never else s) for k, (s, _) in st.items()}
            if st and all(s in ENDED for s, _ in st.values()):
                self.pending.discard(job)
                return {k: s for k, (s, _) in st.items()}
            time.sleep(0.25)
        print(f"slurm: job {job} did not end within {timeout} s: {st}", flush=True)
        return {k: s for k, (s, _) in st.items()}
