# pumptrack developer targets. PYTHON defaults to the project's virtual environment when present.
PYTHON ?= $(if $(wildcard .venv/bin/python),.venv/bin/python,python3)
SOLVE = $(PYTHON) -m pumptrack.solve --out results

.PHONY: help derive check-appendix test solve figures report docs docs-periodic docs-rider docs-club docs-line api bench lint clean

help:
	@echo "make derive          derive the model, check Appendix A, regenerate pumptrack/generated/ and the survey track"
	@echo "make check-appendix  only the Appendix A report"
	@echo "make test            run the test suite"
	@echo "make solve           solve the paper's OCP into results/"
	@echo "make figures         redraw the figures of results/ (solves first if needed)"
	@echo "make report          rewrite results/report.md (solves first if needed)"
	@echo "make docs            docs/results/ (the paper), docs/tracks/oval/ (and its periodic/), docs/jumps/ (and its optimum/): reports, summaries, PNGs; docs/viewer.png"
	@echo "make docs-periodic   only docs/tracks/oval/periodic/ (a steady lap of the oval at 150 W)"
	@echo "make docs-rider      only docs/rider/pumping_rollers.png (ideal against realistic on the rollers)"
	@echo "make docs-club       only docs/tracks/club/ (the README's tour: a stadium from a builder's numbers, ridden realistically, its guide)"
	@echo "make docs-line       only docs/line/paper/ (the paper's problem with the line free across the torus)"
	@echo "make api             the API reference from the docstrings (Sphinx) into build/api/"
	@echo "make bench           benchmarks (python -m bench, a repository tool like derive/) into bench/results.json and bench/results.md, then the track corpus (hours) into bench/corpus.json and bench/corpus.md"
	@echo "make lint            ruff, then mypy"

derive:
	$(PYTHON) -m derive
	$(PYTHON) -m derive.survey

check-appendix:
	$(PYTHON) -m derive.check_appendix

test:
	$(PYTHON) -m pytest

solve:
	$(SOLVE)

# Solve only when there is no result yet; `make solve` always solves again.
results/summary.json:
	$(SOLVE)

figures: results/summary.json
	$(PYTHON) -m pumptrack.plots results

report: results/summary.json
	$(PYTHON) -m pumptrack.report results

# The committed copy for the README: PNGs only (no SVG, no CSV, no ride.html), the report linking
# just those, and docs/viewer.png: ride.html in headless Chromium after 1.5 s of play.
docs:
	$(PYTHON) -m pumptrack.solve --quiet --out docs/results
	$(PYTHON) -m pumptrack.view.browser docs/results/ride.html docs/viewer.png
	rm -f docs/results/*.svg docs/results/trajectory.csv docs/results/warm_start.json docs/results/ride.html
	$(PYTHON) -m pumptrack.report docs/results
	$(PYTHON) -m pumptrack.solve --quiet --track oval --ideal --out docs/tracks/oval
	rm -f docs/tracks/oval/*.svg docs/tracks/oval/trajectory.csv docs/tracks/oval/warm_start.json docs/tracks/oval/ride.html
	$(PYTHON) -m pumptrack.report docs/tracks/oval
	$(MAKE) docs-periodic
	$(MAKE) docs-rider
	$(MAKE) docs-club
	$(MAKE) docs-line
	$(PYTHON) -m pumptrack.simulate --scenario roller-benchmark --jumps --quiet --out docs/jumps
	rm -f docs/jumps/*.svg docs/jumps/trajectory.csv
	$(PYTHON) -m pumptrack.solve --scenario roller-benchmark --jumps --quiet --out docs/jumps/optimum
	rm -f docs/jumps/optimum/*.svg docs/jumps/optimum/trajectory.csv docs/jumps/optimum/ride.html

# The pumping on the rollers, ideal against realistic (docs/api/guide/rider.md); also run alone.
docs-rider:
	$(PYTHON) -m pumptrack.solve --quiet --no-figures --track rollers --objective min-time --ideal --out build/rider/ideal
	$(PYTHON) -m pumptrack.solve --quiet --no-figures --track rollers --objective min-time --out build/rider/realistic
	$(PYTHON) -m pumptrack.compare build/rider/ideal build/rider/realistic --out docs/rider/pumping_rollers.png

# The paper's problem with the line free across the torus (docs/api/guide/free-line.md); also
# run alone.
docs-line:
	$(PYTHON) -m pumptrack.solve --quiet --line free --out docs/line/paper
	rm -f docs/line/paper/*.svg docs/line/paper/trajectory.csv docs/line/paper/warm_start.json docs/line/paper/ride.html
	$(PYTHON) -m pumptrack.report docs/line/paper

# The README's tour: a club stadium from a builder's numbers, ridden by the realistic default
# (docs/tracks/club/: the track file, its samples, the run's report, figures and guide); also
# run alone.
docs-club:
	mkdir -p docs/tracks/club
	$(PYTHON) -m pumptrack.tracks new stadium --lap 45 --radius 3.5 --bank 45 --rollers 3 --roller-height 0.35 --out docs/tracks/club/club.toml
	$(PYTHON) -m pumptrack.solve --quiet --track docs/tracks/club/club.toml --out docs/tracks/club/run
	rm -f docs/tracks/club/run/*.svg docs/tracks/club/run/trajectory.csv docs/tracks/club/run/warm_start.json docs/tracks/club/run/ride.html
	$(PYTHON) -m pumptrack.report docs/tracks/club/run

# A steady lap of the oval with asphalt losses at a mean positive link power of 150 W (README,
# Periodic); also run alone.
docs-periodic:
	$(PYTHON) -m pumptrack.solve --quiet --track oval --ideal --losses asphalt --power 150 --out docs/tracks/oval/periodic
	rm -f docs/tracks/oval/periodic/*.svg docs/tracks/oval/periodic/trajectory.csv docs/tracks/oval/periodic/warm_start.json docs/tracks/oval/periodic/ride.html
	$(PYTHON) -m pumptrack.report docs/tracks/oval/periodic

# Every warning is an error (-W); --keep-going lists them all before failing.
api:
	$(PYTHON) -m sphinx -W --keep-going -q -b html docs/api build/api
	@echo "wrote build/api/index.html"

bench:
	$(PYTHON) -m bench
	$(PYTHON) -m bench --only corpus

lint:
	$(PYTHON) -m ruff check .
	$(PYTHON) -m mypy

clean:
	rm -rf build *.egg-info .pytest_cache .ruff_cache .mypy_cache
	find . -name __pycache__ -prune -exec rm -rf {} +
