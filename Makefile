# FaceDrive developer commands. Each target sets up its own virtual environment first
# (.venv, pinned by requirements.txt), so a fresh clone needs nothing but Python 3.11.
#
#   make demo    the main job on the bundled sample; results in out/demo/
#   make test    the whole test suite (what CI runs)
#   make bench   the benchmarks under bench/ (not tests; they print ratios)
#   make build   the extension zips, one per platform, in build/dist/
#   make sample  re-make sample_blends/ (the sample head filmed while driven by a known laugh) and the
#                shipped sample head (facedrive_addon/samples/sample_head.npz)

PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
READY  := $(VENV)/.ready

.PHONY: demo test bench build sample clean

$(READY): requirements.txt
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else \
	  "FaceDrive needs Python 3.11 (the Python of the bpy 5.0.1 module); found " + sys.version.split()[0] + \
	  ". Run: make PYTHON=/path/to/python3.11")'
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --disable-pip-version-check --quiet -r requirements.txt
	@touch $@

demo: $(READY)
	$(PY) scripts/demo.py --out out/demo

test: $(READY)
	$(PY) -m pytest

bench: $(READY)
	$(PY) bench/run_all.py

build: $(READY)
	$(PY) scripts/build_extension.py

# The sample scene is saved by the oldest supported Blender (4.2 LTS), so that every version opens it.
BPY42 := build/venv-bpy42-dev
$(BPY42)/.ready:
	$(PYTHON) -m venv $(BPY42)
	$(BPY42)/bin/python -m pip install --disable-pip-version-check --quiet bpy==4.2.23 numpy==1.26.4 \
	  scipy==1.15.3 opencv-contrib-python-headless==4.11.0.86
	@touch $@

sample: $(READY) $(BPY42)/.ready
	$(PY) scripts/make_sample_head_data.py
	$(BPY42)/bin/python scripts/make_sample.py

clean:
	rm -rf $(VENV) out build .pytest_cache
