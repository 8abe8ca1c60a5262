"""Batch jobs: parsing with clear errors, outputs, resume, failures that do not stop the rest."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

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


def test_resume_renders_again_what_an_edited_job_asks_for_differently(tmp_path, renderer):
    """Files of another size or aux set are another job's: resuming the edited one replaces them."""
    out = tmp_path / "out"
    text = JOB.format(out=out).replace("gif = true", "gif = false")
    run_job(load_job(write_job(tmp_path, text)), renderer, quiet=True)
    more_aux = load_job(write_job(tmp_path, text.replace('aux = ["uv"]', 'aux = ["uv", "depth"]')))
    report = run_job(more_aux, renderer, resume=True, quiet=True)
    assert (report.written, report.skipped, report.stale) == (6, 0, 6)
    assert set(np.load(out / "bricks-relief-000.npz").files) == {"uv", "depth"}
    bigger = load_job(write_job(tmp_path, text.replace('aux = ["uv"]', 'aux = ["uv", "depth"]')
                                .replace("size = 32", "size = 40")))
    report = run_job(bigger, renderer, resume=True, quiet=True)
    assert (report.written, report.stale) == (6, 6) and iio.imread(out / "bricks-relief-000.png").shape == (40, 40, 4)
    (out / "bricks-normal-001.npz").write_bytes(b"not an npz")
    cut = out / "bricks-relief-002.png"
    cut.write_bytes(cut.read_bytes()[:len(cut.read_bytes()) // 2])   # a copy cut short: its header is whole
    report = run_job(bigger, renderer, resume=True, quiet=True)
    assert (report.written, report.skipped, report.stale) == (2, 4, 2)
    assert iio.imread(cut).shape == (40, 40, 4)


def test_resume_renders_again_an_item_whose_parameters_or_maps_were_edited(tmp_path, renderer):
    """--resume kept the old images of an edited depth_scale or a height map rewritten in place:
    the PNG was the right size, so it counted as done."""
    out, height = tmp_path / "out", tmp_path / "h.png"
    iio.imwrite(height, np.tile(np.linspace(0, 255, 16, dtype=np.uint8), (16, 1)))
    text = (JOB.format(out=out).replace("gif = true", "gif = false")
            .replace('pattern = "bricks"', f'height = "{height}"\ndepth_scale = 0.08'))
    run_job(load_job(write_job(tmp_path, text)), renderer, quiet=True)
    report = run_job(load_job(write_job(tmp_path, text)), renderer, resume=True, quiet=True)
    assert (report.written, report.skipped) == (0, 6)
    before = iio.imread(out / "bricks-relief-000.png")
    deeper = load_job(write_job(tmp_path, text.replace("depth_scale = 0.08", "depth_scale = 0.12")))
    report = run_job(deeper, renderer, resume=True, quiet=True)
    assert (report.written, report.skipped, report.stale) == (6, 0, 6)
    assert not np.array_equal(iio.imread(out / "bricks-relief-000.png"), before)
    iio.imwrite(height, np.tile(np.linspace(0, 255, 16, dtype=np.uint8), (16, 1)).T)   # rewritten in place
    report = run_job(deeper, renderer, resume=True, quiet=True)
    assert (report.written, report.skipped, report.stale) == (6, 0, 6)
    report = run_job(deeper, renderer, resume=True, quiet=True)
    assert (report.written, report.skipped) == (0, 6)


def test_resume_renders_again_an_item_whose_npz_an_earlier_run_left(tmp_path, renderer):
    """A run without aux re-rendered the PNGs and left the npz of an earlier run with aux: turning
    aux back on, --resume kept those buffers (of another size, or of old maps) as this job's."""
    out = tmp_path / "out"
    text = JOB.format(out=out).replace("gif = true", "gif = false")
    run_job(load_job(write_job(tmp_path, text)), renderer, quiet=True)
    bigger = text.replace("size = 32", "size = 40")
    without = load_job(write_job(tmp_path, bigger.replace('aux = ["uv"]', "aux = []")))
    run_job(without, renderer, quiet=True)   # the npz beside a PNG of other parameters read as its buffers
    assert not list(out.glob("*.npz"))
    np.savez(out / "bricks-relief-001.npz", uv=np.zeros((40, 40, 2)))   # and one a copy brought back
    report = run_job(without, renderer, resume=True, quiet=True)
    assert (report.written, report.skipped, report.stale) == (1, 5, 1) and not list(out.glob("*.npz"))
    run_job(load_job(write_job(tmp_path, text)), renderer, quiet=True)
    run_job(without, renderer, resume=True, quiet=True)
    report = run_job(load_job(write_job(tmp_path, bigger)), renderer, resume=True, quiet=True)
    assert (report.written, report.skipped, report.stale) == (6, 0, 6)
    assert np.load(out / "bricks-relief-000.npz")["uv"].shape == (40, 40, 2)
    report = run_job(load_job(write_job(tmp_path, bigger)), renderer, resume=True, quiet=True)
    assert (report.written, report.skipped) == (0, 6)


def test_an_item_s_digest_is_of_the_files_as_its_render_read_them(tmp_path, renderer, monkeypatch):
    """The digest was taken when the PNG was written, on the encoder thread: a map rewritten while
    items were waiting to be written gave their old images the new map's digest, and --resume
    kept them."""
    import relief_wgpu.batch as batch

    out, height = tmp_path / "out", tmp_path / "h.png"
    iio.imwrite(height, np.tile(np.linspace(0, 255, 16, dtype=np.uint8), (16, 1)))
    text = (JOB.format(out=out).replace("gif = true", "gif = false").replace('aux = ["uv"]', "aux = []")
            .replace('pattern = "bricks"', f'height = "{height}"'))
    job = load_job(write_job(tmp_path, text))
    real_write = batch.write_item

    def write_after_an_edit(*args):   # the map is rewritten between the first render and its write
        if not out.is_dir() or not any(out.iterdir()):
            time.sleep(0.01)
            iio.imwrite(height, np.tile(np.linspace(0, 255, 16, dtype=np.uint8), (16, 1)).T)
        real_write(*args)

    monkeypatch.setattr(batch, "write_item", write_after_an_edit)
    run_job(job, renderer, quiet=True, overlap=False)
    monkeypatch.setattr(batch, "write_item", real_write)
    report = run_job(load_job(write_job(tmp_path, text)), renderer, resume=True, quiet=True)
    assert (report.stale, report.written, report.skipped) == (1, 1, 5)   # the first image is of the old map


def test_an_orbit_circles_the_views_target(tmp_path):
    """The orbit circled the origin whatever the target: a turntable of an off-centre target zoomed
    in and out (1.14 to 2.10 units away)."""
    text = BASE.replace("eyes = [[0.0, 0.9, 1.1]]", "orbit = { count = 4, radius = 1.3, height = 0.9 }\n"
                                                    "target = [0.6, 0.0, -0.2]")
    job = load_job(write_job(tmp_path, text.replace("{out}", str(tmp_path / "out"))))
    target = np.array([0.6, 0.0, -0.2])
    eyes = np.array([item.scene.camera.eye for item in job.items if item.technique == "relief"])
    assert np.allclose(eyes[:, 1], 0.9) and np.allclose(np.hypot(*(eyes - target)[:, [0, 2]].T), 1.3)


def test_a_home_folder_in_a_job_is_the_users_as_on_a_command_line(tmp_path, monkeypatch):
    """dir = "~/renders" made a folder named "~" in the working folder; height = "~/h.png" did not exist."""
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    (tmp_path / "home").mkdir()
    iio.imwrite(tmp_path / "home" / "h.png", np.zeros((8, 8), np.uint8))
    text = BASE.replace('dir = "{out}"', 'dir = "~/renders"').replace('name = "s"', 'name = "s"\nheight = "~/h.png"')
    job = load_job(write_job(tmp_path, text))
    assert job.out_dir == tmp_path / "home" / "renders"
    assert {item.scene.height for item in job.items} == {str(tmp_path / "home" / "h.png")}


def test_a_scene_s_clip_planes_are_its_own(tmp_path):
    """A mesh in centimetres needs a far plane past 100: the [[scene]] says so, as --far does."""
    text = (BASE.replace('name = "s"', 'name = "s"\nfar = 500.0\nnear = 0.5')
            .replace("[[0.0, 0.9, 1.1]]", "[[0.0, 300, 300]]"))
    camera = load_job(write_job(tmp_path, text.replace("{out}", str(tmp_path / "out")))).items[0].scene.camera
    assert (camera.near, camera.far) == (0.5, 500.0)


def test_turntables_are_not_made_of_frames_another_job_left_or_outside_the_output_folder(tmp_path, renderer):
    """--assemble after a size edit crashed on frames of two sizes (or wrote old-size GIFs without
    a word), and --gif given on the command line skipped the name check the job file's gets."""
    from relief_wgpu.batch import Report, turntables

    out = tmp_path / "out"
    job = load_job(write_job(tmp_path, JOB.format(out=out)))
    run_job(job, renderer, quiet=True)
    bigger = load_job(write_job(tmp_path, JOB.format(out=out).replace("size = 32", "size = 40")))
    report = Report()
    turntables(bigger, report)
    assert len(report.failures) == 2
    assert all("made for other settings or input files" in problem for _, problem in report.failures)
    away = write_job(tmp_path, JOB.format(out=out).replace("gif = true", "gif = false")
                     .replace('name = "bricks"', 'name = "../../away"')
                     .replace("[output]", '[output]\nname = "{technique}{view}"'))
    with pytest.raises(ParameterError, match=r"puts '\.\./\.\./away-normal\.gif' outside the output folder"):
        load_job(away, gif=True)
    assert not list(tmp_path.glob("away*"))


def test_a_frame_another_run_rewrites_as_the_turntable_is_made_is_not_taken(tmp_path, renderer, monkeypatch):
    """Found from outside: the frames were checked, then read again from disk; a job writing into the
    same folder in between put its frames into this job's GIF, which reported 0 failed."""
    from relief_wgpu import batch

    out = tmp_path / "out"
    job = load_job(write_job(tmp_path, JOB.format(out=out)))
    run_job(job, renderer, quiet=True)
    other = load_job(write_job(tmp_path, JOB.format(out=tmp_path / "other").replace('pattern = "bricks"',
                                                                                  'pattern = "tiles"')))
    run_job(other, renderer, quiet=True)
    checked = batch.item_state

    def then_overwritten(item, aux, digest=None):
        state = checked(item, aux, digest)
        if item.path.name == "bricks-relief-002.png":   # the group's last check: the other job writes now
            (out / "bricks-relief-000.png").write_bytes((tmp_path / "other" / "bricks-relief-000.png").read_bytes())
        return state

    monkeypatch.setattr(batch, "item_state", then_overwritten)
    report = batch.Report()
    batch.turntables(job, report)
    assert [(Path(path).name, "bricks-relief-000.png changed as the turntable was made" in problem)
            for path, problem in report.failures] == [("bricks-relief.gif", True)]


def test_the_default_names_sort_in_view_order_past_a_thousand_views(tmp_path):
    """{view:03d} gave view 1000 a name that sorts before view 999's."""
    text = 'techniques = ["texture"]\n' + BASE.replace("eyes = [[0.0, 0.9, 1.1]]", "orbit = { count = 1001 }")
    names = [item.path.name for item in load_job(write_job(tmp_path, text.replace("{out}", "out"))).items]
    assert names[:2] == ["s-texture-0000.png", "s-texture-0001.png"] and sorted(names) == names
    assert load_job(write_job(tmp_path, BASE.replace("{out}", "out"))).items[0].path.name == "s-texture-000.png"


def test_a_job_for_other_workers_names_its_files_absolutely(tmp_path, monkeypatch):
    """Ray actors run in the folder the cluster was started from: a relative dir or height map
    went there (16 written, the folder the summary named empty)."""
    from relief_wgpu.batch import absolute_job

    monkeypatch.chdir(tmp_path)
    iio.imwrite(tmp_path / "h.png", np.zeros((8, 8), np.uint8))
    (tmp_path / "plane").mkdir()   # built-in names stay names, whatever the folder holds (it made an
    (tmp_path / "sky").mkdir()     # actor look for a mesh file '/.../plane', a cube map folder '/.../sky')
    text = BASE.replace('dir = "{out}"', 'dir = "rel"').replace('name = "s"', 'name = "s"\nheight = "h.png"\n'
                                                                              'envmap = "sky"')
    job = absolute_job(load_job(write_job(tmp_path, text)))
    assert job.out_dir == tmp_path / "rel" and all(item.path.is_absolute() for item in job.items)
    assert {item.scene.height for item in job.items} == {str(tmp_path / "h.png")}
    assert {(item.scene.mesh, item.scene.envmap) for item in job.items} == {("plane", "sky")}


def test_one_failing_item_does_not_stop_the_others(tmp_path, capsys):
    out = tmp_path / "out"
    (tmp_path / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n not really")
    text = JOB.format(out=out) + f'\n[[scene]]\nname = "broken"\nheight = "{tmp_path / "corrupt.png"}"\n'
    assert main(["batch", write_job(tmp_path, text), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "FAILED" in err and "corrupt.png" in err
    assert (out / "bricks-relief-000.png").is_file()                     # the good scene still rendered
    assert not (out / "broken-relief-000.png").exists()


def test_a_bad_material_is_read_once_and_reported_once_in_the_job_files_terms(tmp_path, capsys, monkeypatch):
    """Every view of a material whose normal map tilts against its heights fails alike: its files
    are decoded once, not once per item, and the problem is printed once, naming the [[scene]]
    keys that fix it, not only the command line's options."""
    from test_materials import write_set

    from relief_wgpu import images

    folder = write_set(tmp_path / "set", {"height": "rock_height.png", "normal": "rock_normal_gl.png"},
                       convention="dx")   # stored DX, named GL
    decoded = []
    load_normal_map = images.load_normal_map
    monkeypatch.setattr(images, "load_normal_map", lambda *a, **k: decoded.append(a) or load_normal_map(*a, **k))
    out = tmp_path / "out"
    text = (JOB.format(out=out).replace("gif = true", "gif = false")
            .replace('pattern = "bricks"', f'material = "{folder}"')
            .replace("eyes = [[0.0, 0.9, 1.1]]", "eyes = [[0.0, 0.9, 1.1], [0.5, 0.9, 1.0], [0.0, 1.2, 0.4]]"))
    job = write_job(tmp_path, text)
    assert main(["batch", job, "--quiet"]) == 1
    err = capsys.readouterr().err
    assert len(decoded) == 1
    assert err.count("FAILED") == 1 and f"and {len(load_job(job).items) - 3} more" in err   # 3 of them named
    assert "(in a job file: --normal-convention is [[scene]] normal_convention" in err
    assert "--height-invert is [[scene]] height_invert = true" in err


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


def test_a_job_file_saved_with_a_byte_order_mark_is_read(tmp_path, renderer):
    """Notepad's and PowerShell 5's UTF-8: "not valid TOML: Invalid statement (at line 1, column 1)"."""
    path = tmp_path / "job.toml"
    path.write_bytes(b"\xef\xbb\xbf" + BASE.replace("{out}", str(tmp_path / "out")).encode())
    assert [item.path.name for item in load_job(path).items][:1] == ["s-texture-000.png"]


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
    with pytest.raises(ParameterError, match=r"MP4 turntables need imageio-ffmpeg"):   # before rendering, which
        run_job(job, renderer, quiet=True)                                              # it came after
    assert not list(out.glob("*.png")) and not list(out.glob("*.mp4"))


def test_an_output_folder_that_cannot_be_written_stops_the_job_before_it_renders(tmp_path, renderer):
    """A read-only output folder (a read-only mount; root passes permission bits) was found only
    after every item had rendered, one FAILED line per item."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "sub").write_text("a file where the template wants a folder")
    job = load_job(write_job(tmp_path, JOB.format(out=out).replace("gif = true", "gif = false")
                             .replace("[output]", '[output]\nname = "sub/{scene}-{technique}-{view}"')))
    with pytest.raises(ParameterError, match=r"'.*sub' is not a directory.*\(nothing was rendered\)"):
        run_job(job, renderer, quiet=True)


BASE = '[output]\ndir = "{out}"\nsize = 16\n[[scene]]\nname = "s"\n[views]\neyes = [[0.0, 0.9, 1.1]]\n'


# (job file text, what the one-line message must say): also listed in docs/bad-input.md
BAD_JOBS = [
        # the format as an old docstring showed it: `techniques` after [views] belongs to [views]
        (BASE + 'techniques = ["relief"]\n', r"\[views\.techniques\] unknown key; .*: techniques goes at the top, "
                                             r"before the first \[table\]"),
        (BASE.replace("size = 16", "sise = 64"), r"\[output\.sise\] unknown key"),
        (BASE + "orbits = { count = 2 }\n", r"\[views\.orbits\] unknown key"),
        (BASE.replace("size = 16", 'size = 16\ngif = "no"'), r"\[output\.gif\] must be true or false"),
        (BASE + "orbit = { count = true }\n", r"\[views\.orbit\.count\] must be a whole number"),
        (BASE + "orbit = { count = 2, radius = false }\n", r"\[views\.orbit\.radius\] must be a number"),
        (BASE.replace("size = 16", 'size = 16\nname = "all"'), r"\[output\.name\] 'all' gives 'all\.png' to two"),
        # a name with a memory address in it, another in every process: --resume never found the files
        (BASE.replace("size = 16", 'size = 16\nname = "{scene.upper}-{view}"'),
         r"\[output\.name\] bad template .*: \{scene\.upper\} is not a field: write \{scene\}, \{technique\} or"),
        # a character code: a NUL crashed the run, a newline or '/' made other names
        (BASE.replace("size = 16", 'size = 16\nname = "{scene}-{view:c}"'), r"\{view:c\} is not a field"),
        (BASE.replace("size = 16", 'size = 16\nname = "../{scene}-{technique}-{view}"'),
         r"\[output\.name\] puts '\.\./s-texture-0\.png' outside the output folder"),
        (BASE.replace("size = 16", 'size = 16\nname = "{technique}-{view}"\ngif = true')
         .replace('name = "s"', 'name = "../../s"'), r"\[scene\[0\]\.name\] puts '\.\./\.\./s-texture\.gif' outside"),
        (BASE.replace('name = "s"', 'name = "s\\u0000"'),
         r"\[scene\[0\]\.name\] must be a string, not empty and without control"),
        # it named the files "-relief-000.png"
        (BASE.replace('name = "s"', 'name = ""'), r"\[scene\[0\]\.name\] must be a string, not empty"),
        (BASE.replace("size = 16", 'size = 16\naux = ["uv", "uv"]'), r"\[output\.aux\] aux buffer 'uv' is named twice"),
        (BASE.replace('name = "s"', f'name = "{"s" * 300}"'), r"\[output\.name\] gives a file name of 31\d bytes"),
        (BASE.replace("eyes = [[0.0, 0.9, 1.1]]", "eyes = [[true, 0.9, 1.1]]"),
         r"\[views\.eyes\] must be three numbers \[x, y, z\] \(got \[True, 0\.9, 1\.1\]\)"),
        (BASE.replace('name = "s"', 'name = "s"\nfov = "wide"'), r"\[scene\[0\]\.fov\] must be a number"),
        (BASE.replace('dir = "{out}"', "dir = 5"), r"\[output\.dir\] must be a string"),
        (BASE.replace("size = 16", "size = 16\nname = 5"), r"\[output\.name\] must be a string"),
        (BASE.replace('name = "s"', 'name = "s"\nmesh = 5'), r"\[scene\[0\]\.mesh\] must be a string"),
        ('views = 5\n' + BASE.split("[views]")[0], r"\[views\] must be a table"),
        (BASE.replace("eyes = [[0.0, 0.9, 1.1]]", "eyes = 5"), r"\[views\.eyes\] must be a list"),
        ("scene = [1, 2]\n", r"\[scene\] give at least one \[\[scene\]\] table"),
        ('techniques = ["nope"]\n' + BASE, r"\[techniques\] unknown technique 'nope'"),
        (BASE.replace('name = "s"', 'name = "s"\ndepth_scale = nan'),
         r"\[scene\[0\]\.depth_scale\] must be a number \(got nan\)"),
        (BASE.replace('name = "s"', 'name = "s"\nheight = "missing.png"'),
         r"\[scene\[0\]\] height map 'missing\.png' does not exist"),
        (BASE.replace('name = "s"', 'name = "s"\nsteps = 1.5'), r"\[scene\[0\]\.steps\] must be a whole number"),
        (BASE.replace('name = "s"', 'name = "s"\npattern = "bricks"\nmaterial = "mat"'),
         r"\[scene\[0\]\] gives pattern and material: give one of them"),
        (BASE + '[[scene]]\nname = "s"\n', r"\[scene\[1\]\.name\] 's' is also scene\[0\]'s name"),
        ('techniques = ["relief", "relief"]\n' + BASE, r"\[techniques\] lists 'relief' twice: list each once"),
        ('techniques = ["relief"]\n' + BASE.replace('name = "s"', 'name = "s"\nsubdiv = 64'),
         r"\[scene\[0\]\.subdiv\] no technique of this job uses it \(it is a parameter of displacement\)"),
        # "sub/../s" is "s": two images written to one file, silently
        (BASE + '[[scene]]\nname = "sub/../s"\n', r"\[output\.name\] .* gives 's-texture-000\.png' to two images"),
        # the eye is the views', and a job file has no --eye
        (BASE.replace("[[0.0, 0.9, 1.1]]", "[[0.0, 0.9, 1.1], [0.0, 2.0, 0.0]]"),
         r"\[scene\[0\] at views\.eyes\[1\]\] the view direction is parallel .* --eye is \[views\] eyes"),
        (BASE.replace('name = "s"\n', 'name = "s"\n[scene.views]\neyes = []\n'), r"\[scene\[0\]\.views\] unknown key"),
        # refused as each item rendered, after the rest of the job had (exit 1), where render refuses them at once
        (BASE.replace('name = "s"', 'name = "s"\nmesh = "Sphere"'), r"\[scene\[0\]\] unknown mesh 'Sphere'"),
        (BASE.replace('name = "s"', 'name = "s"\nenvmap = "Sky"'), r"\[scene\[0\]\] environment 'Sky' is neither"),
        (BASE.replace("eyes = [[0.0, 0.9, 1.1]]", "orbit = { count = 2, height = -0.5 }"),
         r"\[scene\[0\] at views\.orbit, view 0\] the eye is below the plane"),
        (BASE.replace("[[0.0, 0.9, 1.1]]", "[[0.0, 0.9, 1.1], [0.0, 300, 300]]"),
         r"\[scene\[0\] at views\.eyes\[1\]\] the mesh lies .* beyond the far plane at 100"),
        ('techniques = ["normal", "displacement"]\n' + BASE.replace('name = "s"', 'name = "s"\nshadows = "soft"'),
         r"\[scene\[0\]\.shadows\] no technique of this job uses it \(it is a parameter of parallax, "),
]


@pytest.mark.parametrize("text, message", BAD_JOBS)
def test_every_key_and_value_is_checked_before_anything_renders(tmp_path, capsys, text, message):
    out = tmp_path / "out"
    job = write_job(tmp_path, text.replace("{out}", str(out)))
    with pytest.raises(ParameterError, match=message):
        load_job(job)
    assert main(["batch", job, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and err.count("\n") == 1
    assert not out.exists()                                               # nothing rendered, nothing made


def test_unusable_job_files_and_output_folders_exit_2(tmp_path, capsys):
    (tmp_path / "latin1.toml").write_bytes(b'[output]\ndir = "\xe9t\xe9"\n')
    assert main(["batch", str(tmp_path / "latin1.toml")]) == 2
    assert "not UTF-8" in capsys.readouterr().err
    (tmp_path / "afile").write_text("x")
    for folder, expected in ((tmp_path / "afile", "is a file"), (tmp_path / "afile" / "below", "cannot be created"),
                             (Path("/proc/relief-wgpu-test"), "cannot be created")):
        assert main(["batch", write_job(tmp_path, BASE.replace("{out}", str(folder))), "--quiet"]) == 2
        assert expected in capsys.readouterr().err


def test_a_template_may_make_sub_folders(tmp_path, renderer):
    out = tmp_path / "out"
    text = BASE.replace("{out}", str(out)).replace("size = 16", 'size = 16\nname = "{technique}/{view}"')
    job = load_job(write_job(tmp_path, 'techniques = ["normal", "relief"]\n' + text))
    assert run_job(job, renderer, quiet=True).written == 2
    assert (out / "relief" / "0.png").is_file() and (out / "normal" / "0.png").is_file()


SIGNAL_JOB = """techniques = ["relief", "normal", "parallax", "secant"]
[output]
dir = "{out}"
size = 96
aux = ["uv", "depth", "normal"]
[[scene]]
name = "a"
[views]
orbit = {{ count = 10, radius = 1.3, height = 0.9 }}
"""


def incomplete(out: Path) -> tuple[list[str], list[str]]:
    """(PNGs without their npz, leftover temporary files)."""
    pngs = [p.name for p in out.glob("*.png") if not p.name.startswith(".") and not p.with_suffix(".npz").is_file()]
    return pngs, [p.name for p in out.glob(".*")]


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_killed_batch_leaves_no_half_item_and_resume_completes_it(tmp_path, sig):
    out = tmp_path / "out"
    job = write_job(tmp_path, SIGNAL_JOB.format(out=out))
    command = [sys.executable, "-m", "relief_wgpu", "batch", job, "--quiet"]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(list(out.glob("*.png"))) < 6 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    written = len([p for p in out.glob("*.png") if not p.name.startswith(".")])
    assert 0 < written < 40, "the batch was not interrupted mid-run"
    if sig == signal.SIGTERM:
        assert proc.returncode == 143 and "terminated" in err and "Traceback" not in err
        assert incomplete(out) == ([], [])
    else:
        assert incomplete(out)[0] == []            # the npz is written first: a PNG means a whole item
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert len(list(out.glob("*.png"))) == 40 and incomplete(out) == ([], [])
    assert f"{written} skipped" in resumed.stdout or f"{written - 1} skipped" in resumed.stdout


def test_the_command_gives_back_the_signal_handler_it_set(capsys):
    """SIGTERM raises Terminated only while a command runs: in the interpreter's exit afterwards it
    was raised inside an exit handler, which printed a traceback and ignored it (exit status 0)."""
    before = signal.getsignal(signal.SIGTERM)
    assert main(["techniques"]) == 0
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_sigterm_in_wgpus_own_code_is_put_off_not_raised_there():
    """Raised in a callback of the native library (through cffi, perhaps inside the logging it
    calls), Terminated would be printed and swallowed: the signal lost."""
    import logging
    import os

    import wgpu

    from relief_wgpu.cli import _in_native_callback

    def compiled(folder: str, text: str) -> dict:
        space: dict = {}
        exec(compile(text, os.path.join(folder, "probe_frames.py"), "exec"), space)
        return space

    stdlib = compiled(os.path.dirname(os.__file__),
                      "import sys\ndef basename(check):\n    return check(sys._getframe())\n")
    logs = compiled(os.path.dirname(logging.__file__), "def log(check, below):\n    return below(check)\n")
    callback = compiled(os.path.dirname(wgpu.__file__),
                        "def callback(log, check, below):\n    return log(check, below)\n")
    # wgpu -> logging -> what logging calls (os.path, threading) -> the signal
    assert callback["callback"](logs["log"], _in_native_callback, stdlib["basename"])
    assert not logs["log"](_in_native_callback, stdlib["basename"])          # logging called from our code
    assert not _in_native_callback(sys._getframe())


def test_a_sigterm_after_the_command_goes_to_the_handler_it_replaced(monkeypatch):
    from relief_wgpu import cli

    seen = []
    monkeypatch.setattr(cli, "_previous_handler", lambda signum, frame: seen.append(signum))
    cli._terminate(signal.SIGTERM, None)                                    # not running: no Terminated
    assert seen == [signal.SIGTERM]
    monkeypatch.setattr(cli, "_previous_handler", signal.SIG_IGN)
    cli._terminate(signal.SIGTERM, None)                                    # ignored, as it was


def test_a_starting_shard_leaves_the_temporary_files_of_running_ones(tmp_path):
    """Shards of one job share its folder (docs/batch.md: a Slurm array). One that starts removes
    what interrupted runs left, not the files other shards are writing at that moment."""
    from relief_wgpu import images
    from relief_wgpu.batch import prepare_output

    out = tmp_path / "out"
    job = load_job(write_job(tmp_path, JOB.format(out=out)))
    out.mkdir()
    host = images._host()
    running = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    ended = subprocess.Popen([sys.executable, "-c", "pass"])
    ended.wait()
    try:
        writing = out / f".a.png.{host}-{running.pid}.k2j4h5g6.tmp.png"
        left = out / f".b.png.{host}-{ended.pid}.k2j4h5g6.tmp.png"
        elsewhere = out / ".c.png.othermachine-4242.k2j4h5g6.tmp.png"
        for path in (writing, left, elsewhere):
            path.write_bytes(b"partial")
        prepare_output(job)
        assert writing.exists() and elsewhere.exists() and not left.exists()
        # A caller that has stopped its writers (killed Ray actors, here or elsewhere) names them:
        # theirs go, another shard's still-running writer's file stays.
        assert images.remove_stale_temporaries(out, {("othermachine", 4242)}) == 1
        assert writing.exists() and not elsewhere.exists()
    finally:
        running.kill()


def test_a_relative_output_folder_is_the_working_directory_s_and_the_summary_says_where(tmp_path, monkeypatch,
                                                                                        capsys):
    jobs, work = tmp_path / "jobs", tmp_path / "work"
    jobs.mkdir(), work.mkdir()
    (jobs / "job.toml").write_text(JOB.format(out="out").replace("gif = true", "gif = false"))
    monkeypatch.chdir(work)
    assert main(["batch", str(jobs / "job.toml"), "--quiet"]) == 0
    assert (work / "out" / "bricks-relief-000.png").is_file() and not (jobs / "out").exists()
    assert capsys.readouterr().out.rstrip().endswith(f"; in {work / 'out'}")


def test_a_scene_s_environment_settings_are_render_s(tmp_path, renderer):
    """A job's envmap could only be a backdrop: env_mode, ior, env_rotate, ... were unknown keys."""
    from relief_wgpu.environment import EnvironmentParams

    text = BASE.replace('name = "s"', 'name = "s"\nmesh = "sphere"\nenvmap = "sky"\nenv_mode = "fresnel"\n'
                        'ior = 1.3\nenv_rotate = [0, 30, 0]\nskybox = false')
    job = load_job(write_job(tmp_path, text.replace("{out}", str(tmp_path / "out"))))
    wanted = EnvironmentParams(mode="fresnel", ior=1.3, rotate=(0.0, 30.0, 0.0), skybox=False)
    assert {item.scene.env for item in job.items} == {wanted}
    for extra, key in (('envmap = "sky"\nenv_mode = "fresnel"\nreflectivity = 0.5', "reflectivity"),
                       ('env_mode = "reflect"', "env_mode")):
        bad = BASE.replace('name = "s"', f'name = "s"\n{extra}').replace("{out}", str(tmp_path / "out"))
        with pytest.raises(ParameterError, match=rf"\[scene\[0\]\.{key}\] (changes nothing|is about the environment)"):
            load_job(write_job(tmp_path, bad))


def test_a_target_too_far_is_the_target_s_fault(tmp_path):
    """It was reported at views.eyes[0], which was fine."""
    text = BASE.replace("eyes = [[0.0, 0.9, 1.1]]", "eyes = [[0.0, 0.9, 1.1]]\ntarget = [0.0, 0.0, 5e6]")
    with pytest.raises(ParameterError, match=r"\[views\.target\] target \(0\.0, 0\.0, 5000000\.0\) lies beyond"):
        load_job(write_job(tmp_path, text.replace("{out}", str(tmp_path / "out"))))
