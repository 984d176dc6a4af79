# SNG planner. Every target sets up what is missing first (scripts/setup.sh is idempotent).
#   make test    set up, build, run all C++ and Python tests
#   make demo    set up, then run the main job (world + shipped model, C++ planner over LCM)
#   make spy     lcm-spy with every project type decoded
.PHONY: setup build test demo spy bench lint clean

setup build:
	bash scripts/setup.sh

test: setup
	bash scripts/test.sh

demo: setup
	bash scripts/demo.sh

spy: setup
	scripts/lcm-spy

bench: setup
	bash scripts/bench.sh

lint: setup
	.venv/bin/ruff check python tests

clean:
	rm -rf build
