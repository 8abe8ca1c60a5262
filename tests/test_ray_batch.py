"""Batch beyond one machine (issue 16): --shard splits and Ray actors, on a local Ray cluster."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from relief_wgpu.batch import item_groups, load_job, parse_shard, run_job, shard
from relief_wgpu.errors import ParameterError

JOB = """
techniques = ["normal", "relief", "parallax"]
[output]
dir = "{out}"
size = 32
aux = ["uv"]
{extra}
[[scene]]
name = "bricks"
pattern = "bricks"
[[scene]]
name = "noise"
pattern = "noise"
depth_scale = 0.05
[views]
orbit = {{ count = 4, radius = 1.3, height = 0.9 }}
"""   # 2 scenes x 3 techniques x 4 views = 24 items


def job_file(tmp_path: Path, out: Path, extra: str = "") -> Path:
    path = tmp_path / f"job-{out.name}.toml"
    path.write_text(JOB.format(out=out, extra=extra))
    return path


def files(folder: Path) -> dict[str, bytes]:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("extra", ["", "gif = true"], ids=["items", "turntables"])
def test_shards_are_disjoint_stable_and_whole(tmp_path, extra):
    job = load_job(job_file(tmp_path, tmp_path / "out", extra))
    parts = [shard(job, i, 3) for i in range(3)]
    paths = [{item.path for item in part.items} for part in parts]
    assert sum(len(p) for p in paths) == len(job.items) == 24
    assert set.union(*paths) == {item.path for item in job.items}
    assert all(not (a & b) for k, a in enumerate(paths) for b in paths[k + 1:])
    # Stable: another process (another hash seed: no set or dict order may leak in) splits alike.
    script = ("import sys; from relief_wgpu.batch import load_job, shard; job = load_job(sys.argv[1]); "
              "print([[i.path.name for i in shard(job, k, 3).items] for k in range(3)])")
    again = subprocess.run([sys.executable, "-c", script, job_file(tmp_path, tmp_path / "out", extra)],
                           capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONHASHSEED": "7"})
    assert again.stdout.strip() == str([[i.path.name for i in p.items] for p in parts]), again.stderr
    if extra:   # a turntable's views stay in one shard
        for group in item_groups(job):
            assert any(set(i.path for i in group) <= p for p in paths)


def test_bad_shards_are_refused():
    for text in ("3/3", "-1/2", "1", "a/b", "", "1_0/20", "\uff10/2", " 0/2"):   # int() takes "1_0" and "\uff10"
        with pytest.raises(ParameterError, match="--shard"):
            parse_shard(text)
    with pytest.raises(ParameterError, match="N is the number of shards, at least 1"):
        parse_shard("0/0")


def test_shards_then_assemble_equal_one_run(tmp_path, renderer, capsys):
    from relief_wgpu.cli import main

    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main(["batch", str(job_file(tmp_path, whole, "gif = true")), "--quiet"]) == 0
    parted = job_file(tmp_path, parts)
    for i in range(3):
        assert main(["batch", str(parted), "--shard", f"{i}/3", "--quiet"]) == 0
    assert main(["batch", str(parted), "--assemble", "--gif"]) == 0
    assert files(parts) == files(whole)
    assert main(["batch", str(parted), "--shard", "0/3", "--gif"]) == 2
    assert "--assemble" in capsys.readouterr().err
    assert main(["batch", str(parted), "--shard", "", "--quiet"]) == 2   # an empty $TASK: not the whole job
    assert "--shard is empty" in capsys.readouterr().err


def test_turntables_asked_for_on_the_command_line_get_files_of_their_own(tmp_path, capsys):
    """--gif skipped load_job's check that each turntable has a file of its own: scenes "w" and
    "./w" wrote one GIF over the other."""
    from relief_wgpu.cli import main

    text = job_file(tmp_path, tmp_path / "out").read_text()
    two = (text.replace('name = "bricks"', 'name = "w"').replace('name = "noise"', 'name = "./w"')
           .replace("size = 32", 'size = 32\nname = "{scene:.1}{view}-{technique}"'))   # images apart: w0, .0
    path = tmp_path / "two.toml"
    path.write_text(two)
    assert main(["batch", str(path), "--gif"]) == 2
    assert "gives the turntable 'w-" in capsys.readouterr().err and not (tmp_path / "out").exists()


@pytest.mark.parametrize("extra, message", [(["--ray", "--render-only"], "drop them with --ray"),
                                            (["--actors", "2"], "add --ray"),
                                            (["--assemble", "--shard", "0/2"], "give it alone")])
def test_batch_options_that_do_not_go_together_are_refused(tmp_path, capsys, extra, message):
    from relief_wgpu.cli import main

    assert main(["batch", str(job_file(tmp_path, tmp_path / "out", "gif = true")), *extra]) == 2
    assert message in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_ray_without_the_extra_says_how_to_get_it(tmp_path, monkeypatch):
    import sys

    from relief_wgpu.ray_batch import run_ray_job

    monkeypatch.setitem(sys.modules, "ray", None)   # as if not installed
    with pytest.raises(ParameterError, match=r"pip install 'relief-wgpu\[ray\]'"):
        run_ray_job(load_job(job_file(tmp_path, tmp_path / "out")))


@pytest.fixture(scope="module")
def cluster():
    """A local Ray cluster (the module's Ray-free tests above run without the extra)."""
    ray = pytest.importorskip("ray", reason="the [ray] extra is not installed (make test installs it)")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield ray
    ray.shutdown()


@pytest.fixture(scope="module")
def local_run(tmp_path_factory, renderer):
    tmp = tmp_path_factory.mktemp("local")
    job = load_job(job_file(tmp, tmp / "out"))
    report = run_job(job, renderer, quiet=True)
    assert report.written == 24 and not report.failures
    return files(tmp / "out")


def test_ray_actors_write_what_the_local_run_writes(cluster, tmp_path, local_run):
    from relief_wgpu.ray_batch import run_ray_job

    out = tmp_path / "out"
    report = run_ray_job(load_job(job_file(tmp_path, out)), actors=2, quiet=True)
    assert (report.written, report.failures, report.actors) == (24, [], 2)
    assert sum(report.nodes.values()) == 24 and all("node" in n for n in report.nodes)
    assert files(out) == local_run           # byte for byte: every PNG and npz
    again = run_ray_job(load_job(job_file(tmp_path, out)), actors=2, resume=True, quiet=True)
    assert (again.written, again.skipped) == (0, 24)


def test_a_killed_actors_items_are_finished_by_the_others(cluster, tmp_path, local_run):
    from relief_wgpu.ray_batch import run_ray_job

    killed = []
    out = tmp_path / "out"

    def kill_one(busy):
        if busy and not killed:
            # As if killed mid-write: a temporary file of its own is left (this waits for its chunk).
            host, pid = cluster.get(busy[0].process.remote())[2:]
            (out / f".bricks-relief-0.png.{host}-{pid}.x1y2z3w4.tmp.png").write_bytes(b"half")
            cluster.kill(busy[0])
            killed.append(busy[0])

    report = run_ray_job(load_job(job_file(tmp_path, out)), actors=3, chunk=2, quiet=True, on_chunk=kill_one)
    assert killed and report.written == 24 and not report.failures
    assert not [p.name for p in out.rglob("*.tmp*")]
    assert files(out) == local_run


def test_an_item_that_fails_everywhere_is_reported_once(cluster, tmp_path):
    from relief_wgpu.ray_batch import run_ray_job

    broken = tmp_path / "broken.png"
    broken.write_bytes(b"not a png")
    out = tmp_path / "out"
    text = JOB.format(out=out, extra="").replace('name = "noise"\npattern = "noise"',
                                                 f'name = "noise"\nheight = "{broken}"')
    (tmp_path / "job.toml").write_text(text)
    report = run_ray_job(load_job(tmp_path / "job.toml"), actors=2, quiet=True)
    assert report.written == 12 and len(report.failures) == 12
    assert all("broken.png" in problem and "(on " in problem for _, problem in report.failures)


def test_the_cli_renders_on_ray_and_names_the_nodes(cluster, tmp_path, capsys, local_run):
    from relief_wgpu.cli import main

    out = tmp_path / "out"
    assert main(["batch", str(job_file(tmp_path, out)), "--ray", "--actors", "2", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "24 written" in printed and "(Ray, 2 actors)" in printed and "24 rendered on" in printed
    assert files(out) == local_run


def test_ctrl_c_cancels_a_ray_job_cleanly(tmp_path):
    pytest.importorskip("ray", reason="the [ray] extra is not installed (make test installs it)")
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "out"
    big = JOB.replace("count = 4", "count = 40").replace("size = 32", "size = 96")   # 240 items
    (tmp_path / "job.toml").write_text(big.format(out=out, extra=""))
    proc = subprocess.Popen([sys.executable, "-m", "relief_wgpu", "batch", str(tmp_path / "job.toml"), "--ray",
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(list(out.glob("*.png"))) < 4 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    written = len([p for p in out.glob("*.png") if not p.name.startswith(".")])
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert 0 < written < 240
    assert not [p.name for p in out.glob(".*")]                    # no temporary file left
    assert all(p.with_suffix(".npz").is_file() for p in out.glob("*.png"))


def test_the_cli_hands_the_adapter_to_the_actors(cluster, tmp_path, capsys):
    from relief_wgpu.cli import main

    assert main(["batch", str(job_file(tmp_path, tmp_path / "out")), "--ray", "--adapter", "no-such-gpu",
                 "--quiet"]) == 2
    assert "no Ray actor could make a Renderer" in capsys.readouterr().err


def test_actors_that_cannot_make_a_renderer_stop_the_job_with_the_reason(cluster, tmp_path):
    from relief_wgpu.errors import ReliefError
    from relief_wgpu.ray_batch import run_ray_job

    with pytest.raises(ReliefError, match=r"no Ray actor could make a Renderer: .*no-such-gpu"):
        run_ray_job(load_job(job_file(tmp_path, tmp_path / "out")), actors=2, adapter="no-such-gpu", quiet=True)


def test_a_signal_caught_while_ray_waits_ends_the_run_as_that_signal():
    """SIGTERM's handler raises Terminated inside Ray's C wait, which hands it back as a
    SystemError caused by it: the run ended in that traceback with status 1, not 143."""
    from relief_wgpu.cli import Terminated
    from relief_wgpu.ray_batch import _wait

    class Waiting:
        def wait(self, pending, num_returns):
            try:
                raise Terminated
            except Terminated as signal:
                raise SystemError("returned a result with an exception set") from signal

    with pytest.raises(Terminated):
        _wait(Waiting(), ["job"])


def ray_with_no_cluster(refusal: BaseException) -> object:
    """A stand-in for the ray module whose init raises ``refusal`` (the suite's own cluster would
    otherwise be found); nothing may be shut down, as nothing was started."""
    class Ray:
        @staticmethod
        def is_initialized() -> bool:
            return False

        @staticmethod
        def init(**options: object) -> None:
            raise refusal

        @staticmethod
        def shutdown() -> None:
            raise AssertionError("nothing was started")

    return Ray


def test_no_ray_cluster_at_the_address_is_one_clear_error(tmp_path, monkeypatch):
    """--ray auto with no cluster running ended in ray.init's ConnectionError traceback, exit
    status 1. (Ray itself is stood in for: the suite's own cluster would be found.)"""
    from relief_wgpu import ray_batch

    monkeypatch.setattr(ray_batch, "_ray", lambda: ray_with_no_cluster(ConnectionError("Could not find any running "
                                                                                       "Ray instance.")))
    with pytest.raises(ParameterError, match=r"--ray auto: no Ray cluster there \(Could not find .*ray start --head"):
        ray_batch.run_ray_job(load_job(job_file(tmp_path, tmp_path / "out")), address="auto", quiet=True)


@pytest.mark.parametrize("address, message", [
    ("127.0.0.1:{port}", r"--ray 127.0.0.1:\d+: nothing answers there \(.*\): start the cluster"),
    ("ray://127.0.0.1:{port}", r"nothing answers there"),
    ("headnode", r"--ray headnode: not an address: give HOST:PORT"),
])
def test_an_address_nothing_answers_on_is_refused_at_once(tmp_path, monkeypatch, address, message):
    """ray.init retried an address with no cluster behind it for minutes (a warning every 30 s)."""
    from relief_wgpu import ray_batch

    with socket.socket() as probe:   # a port that was free a moment ago: nothing listens on it
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    monkeypatch.setattr(ray_batch, "_ray", lambda: ray_with_no_cluster(AssertionError("ray.init was reached")))
    with pytest.raises(ParameterError, match=message):
        ray_batch.run_ray_job(load_job(job_file(tmp_path, tmp_path / "out")), address=address.format(port=port),
                              quiet=True)


def test_ray_alone_is_a_local_cluster_not_an_empty_address():
    """--ray with no address was parsed as "", which the empty-option check then refused."""
    from relief_wgpu.cli import _empty_option, build_parser

    args = build_parser().parse_args(["batch", "job.toml", "--ray"])
    assert args.ray == "local" and _empty_option(args) is None
