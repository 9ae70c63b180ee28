# Two set-up commands for a fresh machine (see README):
#   make demo   installs vrr and runs the main job (every figure at the small size)
#   make test   installs what the tests need and runs them
# and for maintainers: make gallery regenerates the README's images (assets/gallery/), make docs
# builds the documentation site into docs/_build/html (offline, warnings as errors)
PYTHON ?= python3
PIP ?= $(PYTHON) -m pip

.PHONY: demo test install llvm chromium gallery gallery-check docs

# $(call apt_get,PACKAGE,WITHOUT IT): install a Debian package when we can (root + apt-get),
# else say what is missing and what follows (WITHOUT IT); never fails the build
apt_get = if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(1)) \
	    || echo "warning: could not install $(1); $(2)"; \
	else \
	  echo "note: $(1) not found and cannot apt-get; $(2)"; \
	fi

# Mitsuba's fast CPU variant needs libLLVM >= 17; Debian 12 ships 14/15. Install Debian's
# libllvm19 when we can (root + apt-get); vrr falls back to the scalar variant without it.
llvm:
	@if ls /usr/lib/*/libLLVM-1[7-9]*.so* /usr/lib/*/libLLVM-2[0-9]*.so* /usr/lib/*/libLLVM.so.1[7-9]* \
	     /usr/lib/*/libLLVM.so.2[0-9]* 2>/dev/null | grep -q .; then \
	  echo "libLLVM >= 17 present"; \
	else $(call apt_get,libllvm19,vrr will use Mitsuba's scalar variant); fi

# vrr view's browser tests drive Debian's Chromium through Playwright (which never downloads a
# browser of its own). Install it when we can (root + apt-get); without it those tests skip.
chromium:
	@if [ -x /usr/bin/chromium ]; then \
	  echo "chromium present"; \
	else $(call apt_get,chromium,the viewer's browser tests will skip); fi

install: llvm
	$(PIP) install -q -e .

demo: install
	$(PYTHON) -m vrr figure all --size small -o out/demo

gallery:
	$(PYTHON) -m vrr.figures.gallery --out assets/gallery

# -E: read every page each time, so a warning in an unchanged page still fails the build;
# check_api.py: every public name is in the built API reference
docs:
	$(PYTHON) -m sphinx -b html -E -W --keep-going -q docs docs/_build/html
	$(PYTHON) docs/check_api.py docs/_build/html

gallery-check:
	$(PYTHON) -m vrr.figures.gallery --out assets/gallery --check

test: llvm chromium
	$(PIP) install -q -e ".[test,docs,denoise]"
	$(PYTHON) -m ruff check .
	$(MAKE) docs
	$(PYTHON) -m pytest -q
