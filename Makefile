# Two commands do everything from a fresh clone: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install clean bench docs docs-serve docs-pictures

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/chainsearch demo

test: $(STAMP)
	$(BIN)/python -m pytest -q

# the site in site/: open site/index.html from disk, or serve it with `make docs-serve`
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict
	@echo "built: open site/index.html in a browser, or run make docs-serve"

# the site served at http://127.0.0.1:8000, rebuilt on every change
docs-serve: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs serve --strict --dev-addr 127.0.0.1:8000

# the pictures of the README and the tutorials, redrawn by their own code
docs-pictures: $(STAMP)
	CHAINSEARCH_UPDATE_DOC_PICTURES=1 $(BIN)/python -m pytest -q README.md docs/tutorials

bench: $(STAMP)
	for f in benchmarks/*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) build site *.egg-info
