"""`relief-wgpu web` (issue 17): the exported page in headless Chromium (SwiftShader) against
`relief-wgpu render` of the same scene, technique by technique."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from conftest import small_camera

from relief_wgpu.errors import ParameterError
from relief_wgpu.renderer import Scene
from relief_wgpu.techniques import REGISTRY
from relief_wgpu.web_check import browser, chromium, page_image
from relief_wgpu.web_export import NAGA_WASM, export_web, naga_entry

# Measured over every technique at 128² (docs/web.md): mean 0.08-0.35 levels, 99th percentile of
# the per-pixel maximum at most 8. Rasterisation rules differ at a few silhouette pixels (max up to
# ~100 there), so the bound is on the mean and the 99th percentile.
MEAN_TOLERANCE = 0.6
P99_TOLERANCE = 12


def test_the_makefile_installs_the_translator_the_exporter_names():
    makefile = (Path(__file__).parents[1] / "Makefile").read_text()
    assert re.search(r"^NAGA_WASM := (\S+)$", makefile, re.M).group(1) == NAGA_WASM


def test_a_missing_translator_says_how_to_install_it(monkeypatch, tmp_path):
    monkeypatch.setenv("RELIEF_WGPU_WEB_TOOLS", str(tmp_path))
    with pytest.raises(ParameterError, match="npm install --prefix"):
        naga_entry()


def _have_translator() -> bool:
    try:
        naga_entry()
        return True
    except ParameterError:
        return False


CAMERA = small_camera(128)


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    return tmp_path_factory.mktemp("web")


@pytest.fixture(scope="module")
def chrome(root):
    """Headless Chromium on the module's exports (the tests that need no browser run without one)."""
    if chromium() is None or not _have_translator():
        pytest.skip("no Chromium or no naga-wasm: make test installs both")
    pytest.importorskip("playwright", reason="playwright is in the [test] extra (make test installs it)")
    with browser(root) as opened:   # one browser for the module: Playwright's sync API allows one
        yield opened


@pytest.fixture(scope="module")
def page(renderer, root, chrome):
    export_web(root / "scene", Scene(camera=CAMERA), renderer=renderer)
    return chrome.open("scene")


def difference(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    d = np.abs(a[..., :3].astype(int) - b[..., :3].astype(int))
    return float(d.mean()), float(np.percentile(d.max(-1), 99))


@pytest.mark.parametrize("name", [t.name for t in REGISTRY])
def test_every_technique_in_the_page_is_the_render(page, renderer, name):
    web = page_image(page, name)
    ours = renderer.render(Scene(technique=name, camera=CAMERA)).color
    mean, p99 = difference(web, ours)
    assert mean <= MEAN_TOLERANCE and p99 <= P99_TOLERANCE, (name, mean, p99)
    assert web[..., :3].std() > 10      # a picture, not a cleared frame


def test_a_live_parameter_repacks_the_material_block(page, renderer):
    """The steps slider writes the Material block through the layout Python generated: a coarse
    linear search in the page is the render's coarse linear search."""
    page.evaluate("""() => { const t = window.relief.manifest.techniques.find(t => t.name === 'linear');
                             t.material.maxSteps = [4]; t.material.minSteps = [4]; }""")
    coarse = page_image(page, "linear")
    page.evaluate("""() => { const t = window.relief.manifest.techniques.find(t => t.name === 'linear');
                             t.material.maxSteps = [32]; t.material.minSteps = [8]; }""")
    ours = renderer.render(Scene(technique="linear", steps=4, min_steps=4, camera=CAMERA)).color
    default = renderer.render(Scene(technique="linear", camera=CAMERA)).color
    assert difference(coarse, ours)[0] <= MEAN_TOLERANCE
    assert difference(coarse, default)[0] > 4 * MEAN_TOLERANCE


def test_the_step_sliders_keep_min_steps_at_most_steps(page):
    """render refuses --min-steps above --steps and the viewer keeps them in order; the page's
    sliders let min_steps pass steps, a search whose count ran the wrong way with the angle."""
    moved = page.evaluate("""() => {
        window.relief.show('linear');
        const slider = (name) => [...document.querySelectorAll('#parameters label')]
            .find(l => l.textContent.startsWith(name + ' = ')).querySelector('input');
        const move = (name, value) => { const s = slider(name); s.value = value;
                                        s.dispatchEvent(new Event('input')); };
        const m = window.relief.manifest.techniques.find(t => t.name === 'linear').material;
        move('steps', 4);
        const down = [m.minSteps[0], m.maxSteps[0], slider('min_steps').value];
        move('min_steps', 40);
        const up = [m.minSteps[0], m.maxSteps[0], slider('steps').value];
        move('steps', 32); move('min_steps', 8);
        return [down, up]; }""")
    assert moved == [[4, 4, "4"], [40, 40, "40"]]


def test_the_manifest_carries_the_renderers_layouts(page):
    """The page binds by the manifest's names: they must be the shaders' own, binding by binding
    (glsl/common/bindings.glsl), whatever the Python tables say."""
    from relief_wgpu.material import MATERIAL_DTYPE, block_layout

    manifest = page.evaluate("window.relief.manifest")
    declared: dict[int, dict[int, str]] = {}
    text = (Path(__file__).parents[1] / "glsl" / "common" / "bindings.glsl").read_text()
    for group, binding, kind, name in re.findall(r"layout\((?:std140, )?set = (\d), binding = (\d+)\) uniform "
                                                 r"(\w+)(?: (\w+))?", text):
        declared.setdefault(int(group), {})[int(binding)] = name or kind.lower()   # a block: its instance
    assert [g["names"] for g in manifest["bindGroups"]] == [[names[b] for b in sorted(names)]
                                                             for _, names in sorted(declared.items())]
    assert manifest["blocks"]["Material"] == json.loads(json.dumps(block_layout(MATERIAL_DTYPE)))
    assert [t["name"] for t in manifest["techniques"]] == [t.name for t in REGISTRY]
    # The page shows displacement's grid as drawn (the footprint's), not the parameter's default.
    displacement = next(t for t in manifest["techniques"] if t["name"] == "displacement")
    subdiv = next(p["value"] for p in displacement["parameters"] if p["name"] == "subdiv")
    assert displacement["mesh"] == f"grid-{subdiv}"


@pytest.mark.parametrize("program", [("glsl/course/bump.vert", "glsl/course/bump.frag"),
                                     (None, "tests/glsl_corpus/shadertoy_uv.frag"),
                                     ("tests/glsl_corpus/phong_sphere.vert", "tests/glsl_corpus/phong_sphere.frag"),
                                     (None, "tests/glsl_corpus/sampler3d.frag"),
                                     (None, "tests/glsl_corpus/sampler1d.frag"),
                                     (None, "tests/glsl_corpus/texture_in_loop.frag")],
                         ids=["course-bump", "shadertoy", "phong-sphere", "sampler3d-and-a-uniform", "sampler1d",
                              "texture-in-a-loop"])
def test_a_glsl_program_runs_in_the_page_as_relief_wgpu_glsl_runs_it(renderer, root, chrome, program, tmp_path):
    """Through the same options as `relief-wgpu glsl`: its own textures (a .npy volume, a one-row
    image) and uniforms go into the page."""
    from relief_wgpu.glsl_command import ProgramArgs
    from relief_wgpu.program import run_program

    checkout = Path(__file__).parents[1]
    vertex, fragment = (checkout / p if p else None for p in program)
    rng = np.random.default_rng(3)
    np.save(tmp_path / "volume.npy", rng.random((4, 16, 16, 3)).astype(np.float32))
    ramp = np.full((1, 64, 4), 255, np.uint8)
    ramp[0, :, 0] = np.arange(64) * 4
    iio.imwrite(tmp_path / "ramp.png", ramp)
    textures = {"volume": str(tmp_path / "volume.npy"), "ramp": str(tmp_path / "ramp.png")}
    uniforms = {"slice": 0.6} if fragment.stem == "sampler3d" else {}
    given = ProgramArgs(vertex, fragment, uniforms, {k: v for k, v in textures.items() if k in fragment.read_text()})
    folder = f"program-{fragment.stem}"
    export_web(root / folder, Scene(camera=CAMERA), ["texture"], renderer=renderer, program=given)
    opened = chrome.open(folder)
    name = opened.evaluate("window.relief.manifest.program.name")
    web = page_image(opened, name)
    ours = run_program(vertex, fragment, uniforms=given.uniforms, textures=given.textures, camera=CAMERA).color
    mean, p99 = difference(web, ours)
    assert mean <= MEAN_TOLERANCE and p99 <= P99_TOLERANCE, (mean, p99)
    assert web[..., :3].std() > 5


def test_a_program_with_subroutines_runs_in_the_page(renderer, root, chrome):
    """naga's WGSL back end refused the dispatcher's switch ("fall-through switch case block"):
    no program with subroutines could be exported."""
    from relief_wgpu.glsl_command import ProgramArgs

    fragment = Path(__file__).parent / "glsl_corpus" / "subroutines.frag"
    given = ProgramArgs(None, fragment, subroutines={"shade": "blue"})
    export_web(root / "subroutines", Scene(camera=CAMERA), ["texture"], renderer=renderer, program=given)
    opened = chrome.open("subroutines")
    assert (page_image(opened, opened.evaluate("window.relief.manifest.program.name"))[..., :3] == [0, 0, 255]).all()


def test_a_failed_export_leaves_no_half_written_page(renderer, tmp_path, monkeypatch):
    from relief_wgpu import web_export

    def broken(sources):
        raise web_export.ShaderError("naga could not translate it (test)")

    monkeypatch.setattr(web_export, "translate", broken)
    with pytest.raises(web_export.ShaderError):
        export_web(tmp_path / "page", Scene(camera=CAMERA), ["texture"], renderer=renderer)
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(web_export.ShaderError):   # nor the folders it made to hold the page
        export_web(tmp_path / "new" / "deeper" / "page", Scene(camera=CAMERA), ["texture"], renderer=renderer)
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "afile").write_text("")
    with pytest.raises(web_export.ParameterError, match="afile' is a file, not a folder"):
        export_web(tmp_path / "afile" / "page", Scene(camera=CAMERA), ["texture"], renderer=renderer)


def test_the_command_line_exports_a_program_with_its_light_mesh_and_a_readable_folder(tmp_path):
    """`web --program` draws the program as `glsl` would: with --light (it had the course light
    whatever was given), on --mesh grid (it stopped: "grid subdivision must be >= 1"); the page
    folder is made readable as any other (mkdtemp's 0700 could not be served)."""
    from relief_wgpu import images
    from relief_wgpu.cli import main

    course = Path(__file__).parents[1] / "glsl" / "course"
    out = tmp_path / "page"
    args = ["web", "-o", str(out), "-t", "texture", "--size", "32", "--mesh", "grid",
            "--program", str(course / "bump.vert"), str(course / "bump.frag")]
    assert main([*args, "--light", "3,0.5,0"]) == 0
    lit = (out / "maps" / "program-block-0.bin").read_bytes()
    assert np.array([3.0, 0.5, 0.0], np.float32).tobytes() in lit          # lightPosition
    assert json.loads((out / "manifest.json").read_text())["program"]["mesh"]["key"] == "program-grid-64"
    assert out.stat().st_mode & 0o777 == images.new_mode(folder=True)
    assert main(args) == 0
    assert np.array([3.0, 0.5, 0.0], np.float32).tobytes() not in (out / "maps" / "program-block-0.bin").read_bytes()
    # The scene's default light given outright is the program's light too (it was taken for "not given").
    assert main([*args, "--light", "0.6,1.6,0.9"]) == 0
    assert np.array([0.6, 1.6, 0.9], np.float32).tobytes() in (out / "maps" / "program-block-0.bin").read_bytes()


def test_a_program_only_nagas_front_end_lacks_is_not_sent_to_glslang_for_a_page(tmp_path, capsys):
    """The page translates the program with naga in the browser: `--compiler glslang`, the hint
    `glsl` gives, changed nothing there."""
    from relief_wgpu.cli import main

    fragment = tmp_path / "m.frag"
    fragment.write_text("void main() { mat2 a = mat2(1.0); gl_FragColor = vec4(matrixCompMult(a, a)[0], 0.0, 1.0); }\n")
    out = tmp_path / "page"
    assert main(["web", "-o", str(out), "-t", "texture", "--size", "32", "--program", str(fragment)]) == 2
    err = capsys.readouterr().err
    assert "matrixCompMult" in err and "reword it for naga's GLSL front end" in err and "--compiler" not in err
    assert not out.exists()


def test_program_options_without_a_program_are_refused(tmp_path, capsys):
    """--srgb, --cull and the rest change only a --program's draw: without one they were ignored."""
    from relief_wgpu.cli import main

    out = tmp_path / "page"
    assert main(["web", "-o", str(out), "-t", "texture", "--size", "32", "--srgb", "--cull", "back"]) == 2
    assert "--cull, --srgb are for your GLSL program" in capsys.readouterr().err
    assert not out.exists()
    assert main(["web", "-o", str(out), "-t", "texture", "--size", "32"]) == 0
    assert "1 technique;" in capsys.readouterr().out


@pytest.mark.parametrize(("options", "message"), [
    (["-t", "relief", "--env-mode", "fresnel"], "--env-mode is about the environment map, and there is none"),
    (["-t", "normal,texture", "--shadows", "hard"], "--shadows changes nothing in normal, texture"),
    (["-t", "relief", "--subdiv", "20"], "--subdiv changes nothing in relief"),
    (["-t", "relief", "--far", "0.5"], "all beyond the far plane at 0.5"),
])
def test_a_page_is_refused_what_render_refuses(tmp_path, capsys, options, message):
    """web took every scene option and wrote a page that ignored it, or showed only background."""
    from relief_wgpu.cli import main

    out = tmp_path / "page"
    assert main(["web", "-o", str(out), "--size", "32", *options]) == 2
    assert message in capsys.readouterr().err and not out.exists()


def test_a_far_mesh_before_a_skybox_is_a_page(tmp_path):
    """As render draws it: the sky behind a mesh beyond the far plane is still an image."""
    from relief_wgpu.cli import main

    assert main(["web", "-o", str(tmp_path / "page"), "-t", "texture", "--size", "32", "--eye", "0,300,300",
                 "--envmap", "sky"]) == 0


def test_a_program_the_browser_refuses_is_reported_and_the_techniques_still_run(renderer, root, chrome):
    """A program naga translated but the browser will not compile (here its WGSL spoilt after the
    export) took the whole page down: the page now says why and draws the techniques."""
    from relief_wgpu.glsl_command import ProgramArgs

    checkout = Path(__file__).parents[1]
    given = ProgramArgs(checkout / "glsl/course/bump.vert", checkout / "glsl/course/bump.frag", {}, {})
    export_web(root / "refused", Scene(camera=CAMERA), ["texture"], renderer=renderer, program=given)
    shader = root / "refused" / "shaders" / "program.fragment.wgsl"
    shader.write_text(shader.read_text().replace("fn main", "fn main_spoilt", 1))
    opened = chrome.browser.new_page()
    opened.goto(f"http://127.0.0.1:{chrome.port}/refused/index.html")
    opened.wait_for_function("window.relief && window.relief.ready", timeout=chrome.timeout_s * 1000)
    errors = opened.evaluate("window.relief.errors")
    assert len(errors) == 1, errors
    assert "program: bump cannot run in this browser (the techniques still do)" in errors[0], errors
    status = opened.evaluate("document.getElementById('status').textContent")   # the device line wrote over it
    assert status.startswith("1 techniques on ") and errors[0] in status, status
    assert opened.evaluate("[...document.getElementById('technique').options].map(o => o.value)") == ["texture"]
    difference_to_render = difference(page_image(opened, "texture"),
                                      renderer.render(Scene(technique="texture", camera=CAMERA)).color)
    assert difference_to_render[0] <= MEAN_TOLERANCE, difference_to_render


def test_a_browser_without_a_feature_the_maps_need_is_told_so(renderer, root, chrome):
    """The page's maps are 32-bit floats, filtered, where the exporting device filters them: a
    browser without float32-filterable failed on a validation error that said nothing of it."""
    needs = ["float32-filterable"] if renderer.gpu.has("float32-filterable") else []
    export_web(root / "features", Scene(camera=CAMERA), ["relief"], renderer=renderer)
    manifest_file = root / "features" / "manifest.json"
    manifest = json.loads(manifest_file.read_text())
    assert manifest["features"] == needs
    manifest["features"] = [*needs, "no-such-feature"]
    manifest_file.write_text(json.dumps(manifest))
    with pytest.raises(RuntimeError, match=r"adapter lacks no-such-feature, which the page's maps need"):
        chrome.open("features")


def test_maps_made_without_float32_filtering_need_no_feature(tmp_path):
    """RELIEF_WGPU_NO_FLOAT32_FILTER=1 makes the maps as a device without the feature does."""
    import os
    import subprocess
    import sys

    out = tmp_path / "page"
    env = {**os.environ, "RELIEF_WGPU_NO_FLOAT32_FILTER": "1"}
    run = subprocess.run([sys.executable, "-m", "relief_wgpu", "web", "-o", str(out), "-t", "relief", "--size", "32"],
                         env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["features"] == [] and manifest["textures"]["heightMap"]["format"] == "r16float"


@pytest.mark.parametrize(("view", "camera"), [
    # the eye inside the grid's box: its front faces cannot cover the grid, a full-screen triangle does
    ("inside", small_camera(128, eye=(0.05, -0.02, 0.1), target=(0.0, -0.05, -0.4))),
    # far and zoomed in: the depth pass's fitted near and far (renderer.prepass_camera) resolve it
    ("far", small_camera(128, eye=(0.0, 12.0, 15.0), fov=4.0)),
])
def test_the_page_draws_displacement_deferred_as_the_renderer_does(renderer, root, chrome, view, camera):
    """The page's two passes are the renderer's: the box or the full-screen triangle
    (renderer.box_in_front), the depth pass's projection fitted to the box."""
    from relief_wgpu.renderer import box_in_front

    scene = Scene(technique="displacement", camera=camera)
    assert box_in_front(scene) == (view == "far")
    export_web(root / view, scene, ["displacement"], renderer=renderer)
    web = page_image(chrome.open(view), "displacement")
    ours = renderer.render(scene).color
    mean, p99 = difference(web, ours)
    assert mean <= MEAN_TOLERANCE and p99 <= P99_TOLERANCE, (mean, p99)
    assert web[..., :3].std() > 10


def test_the_page_replaces_an_earlier_page_but_no_other_folder(renderer, tmp_path, monkeypatch):
    """Exporting moved the page over whatever folder -o named, deleting the user's files (and
    `-o .` deleted the working directory's files, then failed)."""
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    scene = Scene(camera=small_camera(32))
    with pytest.raises(ParameterError, match="holds other files"):
        export_web(mine, scene, ["texture"], renderer=renderer)
    assert (mine / "notes.txt").read_text() == "keep me"
    monkeypatch.chdir(mine)
    with pytest.raises(ParameterError, match="is the working directory"):
        export_web(".", scene, ["texture"], renderer=renderer)
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    page = tmp_path / "page"
    export_web(page, scene, ["texture"], renderer=renderer)
    export_web(page, scene, ["normal"], renderer=renderer)          # an earlier page is replaced
    assert [t["name"] for t in json.loads((page / "manifest.json").read_text())["techniques"]] == ["normal"]
    (page / "NOTES.txt").write_text("keep me")   # put in an earlier page's folder: replacing it deleted them
    (page / "maps" / "mine").mkdir()
    (page / "shaders" / "my_edit.wgsl").write_text("keep me")
    with pytest.raises(ParameterError, match=r"an earlier page, but it holds NOTES\.txt, maps/mine, "
                                             r"shaders/my_edit\.wgsl too"):
        export_web(page, scene, ["texture"], renderer=renderer)
    assert (page / "NOTES.txt").read_text() == "keep me"


def test_a_page_goes_through_a_link_to_its_folder_and_an_obj_name_needs_no_escaping(renderer, tmp_path):
    """-o on a symbolic link to a folder ended in an IsADirectoryError traceback and a temporary
    folder left behind; an OBJ named part#1.obj wrote maps/mesh-part#1-0.*.bin, which the page's
    fetch reads as a URL with a fragment (404)."""
    real, link = tmp_path / "real", tmp_path / "link"
    real.mkdir()
    link.symlink_to(real)
    obj = tmp_path / "part#1.obj"
    obj.write_text("v -0.5 0 -0.5\nv 0.5 0 -0.5\nv 0.5 0 0.5\nv -0.5 0 0.5\nvt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\n"
                   "vn 0 1 0\nf 1/1/1 4/4/1 3/3/1 2/2/1\n")
    export_web(link, Scene(mesh=str(obj), camera=small_camera(32)), ["texture"], renderer=renderer)
    assert link.is_symlink() and (real / "manifest.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "part#1.obj", "real"]
    mesh = json.loads((real / "manifest.json").read_text())["meshes"]
    files = [entry[kind] for entry in mesh.values() for kind in ("vertices", "indices")]
    assert files and all(re.fullmatch(r"maps/[\w.-]+", f) and (real / f).is_file() for f in files), files


def test_a_full_disk_and_a_killed_export_leave_one_clear_error_and_nothing_for_the_next(renderer, tmp_path,
                                                                                      monkeypatch):
    """A full disk ended in an OSError traceback; a SIGKILL left hidden build folders nothing swept,
    and one while the old page was being deleted left a folder every later export refused."""
    from relief_wgpu import images, web_export

    scene = Scene(camera=small_camera(32))
    page = tmp_path / "page"
    export_web(page, scene, ["texture"], renderer=renderer)

    def full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    with monkeypatch.context() as patch:
        patch.setattr(web_export, "_write_texture", full)
        with pytest.raises(web_export.ImageError, match=r"-o .*page: cannot write the page \(No space left on device"):
            export_web(page, scene, ["normal"], renderer=renderer)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page"]   # the earlier page, whole
    # What a kill between the two renames leaves: no page, the old one aside, the new one built.
    host, _ = images.temp_owner()
    dead = 2 ** 22 + 17   # no such process
    for kind in ("aside123", "built456"):   # mkdtemp's 8 characters
        shutil.copytree(page, tmp_path / f".page.{host}-{dead}.{kind}.tmp.d")
    shutil.rmtree(page)
    export_web(page, scene, ["normal"], renderer=renderer)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["page"]
    assert [t["name"] for t in json.loads((page / "manifest.json").read_text())["techniques"]] == ["normal"]
