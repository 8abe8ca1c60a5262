"""Batch jobs: parsing with clear errors, outputs, resume, failures that do not stop the rest."""

from __future__ import annotations

import imageio.v3 as iio
import numpy as np
import pytest

from relief_wgpu.batch import load_job, run_job
from relief_wgpu.cli import main
from relief_wgpu.errors import ParameterError

JOB = """
techniques = ["normal", "relief"]

[output]
dir = "{out}"
size = 32
aux = ["uv"]
gif = true

[[scene]]
name = "bricks"
pattern = "bricks"

[views]
eyes = [[0.0, 0.9, 1.1]]
orbit = {{ count = 2, radius = 1.2, height = 0.8 }}
"""


def write_job(tmp_path, text: str) -> str:
    path = tmp_path / "job.toml"
    path.write_text(text)
    return str(path)


def test_job_renders_every_item_atomically_with_aux_and_turntables(tmp_path, renderer):
    out = tmp_path / "out"
    job = load_job(write_job(tmp_path, JOB.format(out=out)))
    assert len(job.items) == 2 * 3
    report = run_job(job, renderer, quiet=True)
    assert report.written == 6 and not report.failures
    png = out / "bricks-relief-002.png"
    assert iio.imread(png).shape == (32, 32, 4)
    assert np.load(out / "bricks-relief-002.npz")["uv"].shape == (32, 32, 2)
    assert iio.imread(out / "bricks-normal.gif").shape[0] == 3          # a turntable of the three views
    assert not [p for p in out.iterdir() if p.name.startswith(".")]      # no temporary files left


def test_resume_skips_what_exists(tmp_path, renderer):
    out = tmp_path / "out"
    job = load_job(write_job(tmp_path, JOB.format(out=out).replace("gif = true", "gif = false")))
    run_job(job, renderer, quiet=True)
    (out / "bricks-normal-000.png").unlink()
    report = run_job(job, renderer, resume=True, quiet=True)
    assert report.written == 1 and report.skipped == 5


def test_one_failing_item_does_not_stop_the_others(tmp_path, capsys):
    out = tmp_path / "out"
    text = JOB.format(out=out) + '\n[[scene]]\nname = "broken"\nheight = "missing.png"\n'
    assert main(["batch", write_job(tmp_path, text), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "FAILED" in err and "missing.png" in err
    assert (out / "bricks-relief-000.png").is_file()                     # the good scene still rendered
    assert not (out / "broken-relief-000.png").exists()


@pytest.mark.parametrize(
    "text, message",
    [
        ("techniques = [\n[output]\n", "not valid TOML"),
        ("colour = 1\n[[scene]]\n", r"\[colour\] unknown key"),
        ('[[scene]]\nname = "a"\nwobble = 2\n[views]\neyes = [[0, 1, 1]]\n', r"\[scene\[0\]\.wobble\]"),
        ("[[scene]]\n[views]\neyes = [[0, 1]]\n", r"\[views\.eyes\] must be three numbers"),
        ("[[scene]]\n[views]\n", r"\[views\] give eyes"),
        ("[output]\nsize = 'big'\n[[scene]]\n[views]\neyes = [[0, 1, 1]]\n", r"\[output\.size\]"),
    ],
)
def test_malformed_job_files_name_the_key_or_line(tmp_path, text, message):
    with pytest.raises(ParameterError, match=message):
        load_job(write_job(tmp_path, text))


def test_toml_errors_carry_the_line(tmp_path):
    with pytest.raises(ParameterError, match="line 2"):
        load_job(write_job(tmp_path, 'techniques = ["a"]\nsize = = 3\n'))


def test_mp4_without_imageio_ffmpeg_is_a_clear_failure(tmp_path, renderer):
    try:
        import imageio_ffmpeg  # noqa: F401
        pytest.skip("imageio-ffmpeg is installed: nothing to refuse")
    except ImportError:
        pass
    out = tmp_path / "out"
    job = load_job(write_job(tmp_path, JOB.format(out=out).replace("gif = true", "mp4 = true")))
    report = run_job(job, renderer, quiet=True)
    assert report.written == 6                                            # the stills still land
    assert any("imageio-ffmpeg" in problem for _, problem in report.failures)
    assert not list(out.glob("*.mp4"))
