# The README's test command on GitHub's Ubuntu runners, with lavapipe as the Vulkan device
# (as wgpu-py and pygfx test). .ci/run runs the same command.
name: test
on: [push, pull_request]
jobs:
  test:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Debian packages (lavapipe, glslang, Xvfb)
        run: sudo tools/system-deps.sh
      - name: make test
        run: make test PYTHON=python
