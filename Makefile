# pumptrack developer targets. PYTHON defaults to the project's virtual environment when present.
PYTHON ?= $(if $(wildcard .venv/bin/python),.venv/bin/python,python3)

.PHONY: help derive check-appendix test solve figures report bench lint clean

help:
	@echo "make derive          derive the model, check Appendix A, regenerate generated/"
	@echo "make check-appendix  only the Appendix A report"
	@echo "make test            run the test suite"
	@echo "make solve           solve the paper's OCP into results/"
	@echo "make figures         the figures of results/ (solves first if needed)"
	@echo "make report          results/report.md (solves first if needed)"
	@echo "make bench           benchmarks into bench/results.json and bench/results.md"
	@echo "make lint            ruff"

derive:
	$(PYTHON) -m derive

check-appendix:
	$(PYTHON) -m derive.check_appendix

test:
	$(PYTHON) -m pytest

solve:
	$(PYTHON) -m pumptrack.solve --out results

figures report: solve

bench:
	$(PYTHON) -m pumptrack.bench

lint:
	$(PYTHON) -m ruff check .

clean:
	rm -rf build *.egg-info .pytest_cache .ruff_cache
	find . -name __pycache__ -prune -exec rm -rf {} +
