# SNG planner. Every target sets up what is missing first (scripts/setup.sh is idempotent).
#   make test    set up, build, run all C++ and Python tests
#   make demo    set up, then run the main job (world + shipped model, C++ planner over LCM)
#   make spy     lcm-spy with every project type decoded
#   make lint    ruff (ruff.toml) and clang-format (.clang-format) checks; fails on any finding
#   make format  apply ruff's safe fixes and clang-format -i
.PHONY: setup build test demo spy bench lint format clean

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
	bash scripts/lint.sh

format: setup
	bash scripts/lint.sh --fix

clean:
	rm -rf build
