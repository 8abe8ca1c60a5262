"""The GLSL toolchain: includes, defines, error mapping, both compilers."""

from __future__ import annotations

import pytest

from relief_wgpu import shaders
from relief_wgpu.cli import main
from relief_wgpu.errors import ShaderError


def write(root, name, text):
    path = root / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_include_expands_once_and_keeps_a_line_map(tmp_path):
    write(tmp_path, "common/a.glsl", "float a() { return 1.0; }\n")
    write(tmp_path, "common/b.glsl", '#include "common/a.glsl"\nfloat b() { return a(); }\n')
    main_file = write(
        tmp_path, "x.frag", '#version 450\n#include "common/a.glsl"\n#include "common/b.glsl"\nvoid main() {}\n'
    )
    src = shaders.preprocess(main_file, {"STEPS": 8}, root=tmp_path)
    assert src.text.count("float a()") == 1
    assert "#define STEPS 8" in src.text and "#define RELIEF_STAGE_FRAG 1" in src.text
    line = src.text.splitlines().index("float b() { return a(); }") + 1
    assert src.origin(line) == ("common/b.glsl", 2)
    assert src.origin(src.text.splitlines().index("void main() {}") + 1) == ("x.frag", 4)


def test_include_cycle_is_an_error_naming_the_chain(tmp_path):
    write(tmp_path, "common/a.glsl", '#include "common/b.glsl"\n')
    write(tmp_path, "common/b.glsl", '#include "common/a.glsl"\n')
    main_file = write(tmp_path, "x.frag", '#version 450\n#include "common/a.glsl"\nvoid main() {}\n')
    with pytest.raises(ShaderError, match=r"common/b.glsl:1: include cycle: x.frag -> common/a.glsl -> common/b.glsl"):
        shaders.preprocess(main_file, root=tmp_path)


def test_unknown_include_names_file_and_line(tmp_path):
    main_file = write(tmp_path, "x.frag", '#version 450\n\n#include "common/nope.glsl"\nvoid main() {}\n')
    with pytest.raises(ShaderError, match=r"x.frag:3: unknown include 'common/nope.glsl'"):
        shaders.preprocess(main_file, root=tmp_path)


def test_version_must_come_first_and_wgsl_markers_are_refused(tmp_path):
    with pytest.raises(ShaderError, match="first line must be #version"):
        shaders.preprocess(write(tmp_path, "a.frag", "// hi\n#version 450\nvoid main() {}\n"), root=tmp_path)
    with pytest.raises(ShaderError, match=r"a.frag:2: '@fragment'"):
        shaders.preprocess(write(tmp_path, "a.frag", "#version 450\n// @fragment\nvoid main() {}\n"), root=tmp_path)


BROKEN = """#version 450
layout(location = 0) out vec4 color;
#include "common/helper.glsl"
void main() {
    color = vec4(helper(), 0.0, 0.0, 1.0);
}
"""
HELPER = """float helper() {
    float x = 1.0;
    return x + undefinedThing;
}
"""


@pytest.mark.parametrize("compiler", shaders.COMPILERS)
def test_broken_shader_error_names_the_included_file_and_line(tmp_path, gpu, compiler):
    write(tmp_path, "common/helper.glsl", HELPER)
    src = shaders.preprocess(write(tmp_path, "broken.frag", BROKEN), root=tmp_path)
    with pytest.raises(ShaderError) as info:
        shaders.create_module(gpu.device, src, compiler)
    message = str(info.value)
    assert message.startswith("common/helper.glsl:3"), message
    assert "undefinedThing" in message


@pytest.mark.parametrize("compiler", ["naga", "glslang", "both"])
def test_every_shader_compiles(compiler, capsys):
    assert main(["shaders", "--check", "--compiler", compiler]) == 0
    out = capsys.readouterr().out
    assert "FAIL" not in out and "ok" in out


def test_unknown_compiler_is_refused():
    with pytest.raises(ShaderError, match="choose one of: naga, glslang"):
        shaders.check_compiler("fxc")


def test_no_adapter_is_a_clear_error_saying_what_to_install():
    from relief_wgpu.errors import DeviceError
    from relief_wgpu.gpu import select_adapter

    with pytest.raises(DeviceError, match="mesa-vulkan-drivers"):
        select_adapter([], None)


def test_adapter_selection_by_name_and_preference():
    from relief_wgpu.errors import DeviceError
    from relief_wgpu.gpu import select_adapter

    class Fake:
        def __init__(self, device, kind):
            self.info = {"device": device, "description": "", "vendor": "", "backend_type": "Vulkan",
                         "adapter_type": kind}

    cpu, gpu = Fake("llvmpipe (LLVM 15)", "CPU"), Fake("Radeon RX", "DiscreteGPU")
    assert select_adapter([cpu, gpu], None) is gpu                     # a GPU is preferred
    assert select_adapter([cpu, gpu], "LLVMPIPE") is cpu               # by name, case-insensitive
    with pytest.raises(DeviceError, match=r"no adapter matches 'intel'.*llvmpipe"):
        select_adapter([cpu, gpu], "intel")


def test_wgsl_includes_expand_and_errors_name_the_included_file(gpu, monkeypatch, tmp_path):
    (tmp_path / "common").mkdir()
    (tmp_path / "common" / "helper.wgsl").write_text("fn helper() -> f32 {\n    return undefined_thing;\n}\n")
    (tmp_path / "kernel.wgsl").write_text('#include "common/helper.wgsl"\n@compute @workgroup_size(1)\n'
                                          "fn main() { let x = helper(); }\n")
    monkeypatch.setattr(shaders, "wgsl_root", lambda: tmp_path)
    source = shaders.load_wgsl("kernel.wgsl")
    assert "#include" not in source.text and "fn helper" in source.text
    with pytest.raises(ShaderError, match=r"wgsl/common/helper\.wgsl:2:"):
        shaders.create_wgsl_module(gpu.device, "kernel.wgsl")
