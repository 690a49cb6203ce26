# The two commands of the README: `make run` and `make test`. Both install what they need.
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
DB ?= ./asr.sqlite
HOST ?= 127.0.0.1
PORT ?= 8080
CONTRACT_DIR := tests/contract
REDOCLY := $(CONTRACT_DIR)/node_modules/.bin/redocly
SPECTRAL := $(CONTRACT_DIR)/node_modules/.bin/spectral
PRISM := $(CONTRACT_DIR)/node_modules/.bin/prism
WEB_DIR := clients/web

.PHONY: crash-test fuzz docker-check deps build build-server test run demo bench lint clean contract-tools web-tools spec format

deps:
	@bash scripts/install-deps.sh

$(BUILD_DIR)/build.ninja:
	cmake -S . -B $(BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) -DASR_WERROR=ON

build: deps web-tools $(BUILD_DIR)/build.ninja
	cmake --build $(BUILD_DIR) -j $(JOBS)

# The viewer's pinned npm packages: three.js (served at /ui/vendor) and playwright-core (tests).
web-tools: deps
	@if [ ! -f $(WEB_DIR)/node_modules/three/build/three.module.js ] || [ ! -d $(WEB_DIR)/node_modules/playwright-core ]; then cd $(WEB_DIR) && npm ci --no-audit --no-fund --loglevel=error; fi

# Pinned npm tools for the contract (lint + bundling the spec to JSON for the validator).
contract-tools: deps
	@if [ ! -x $(REDOCLY) ] || [ ! -x $(SPECTRAL) ] || [ ! -x $(PRISM) ]; then cd $(CONTRACT_DIR) && npm ci --no-audit --no-fund --loglevel=error; fi

spec: contract-tools
	$(REDOCLY) lint api_spec/openapi.yaml api_spec/robot-protocol.yaml
	$(SPECTRAL) lint --quiet --fail-severity error --ruleset api_spec/.spectral.yaml api_spec/openapi.yaml
	$(REDOCLY) bundle api_spec/openapi.yaml --ext json -o $(BUILD_DIR)/openapi.json
	$(REDOCLY) bundle api_spec/robot-protocol.yaml --ext json -o $(BUILD_DIR)/robot-protocol.json

test: build spec
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# What `make run` needs and no more: the server and the viewer it serves (not the tests).
build-server: deps web-tools $(BUILD_DIR)/build.ninja
	cmake --build $(BUILD_DIR) -j $(JOBS) --target asr-server web_assets

run: build-server
	@bash scripts/run-demo.sh "$(BUILD_DIR)/bin/asr-server" "$(DB)" "$(HOST)" "$(PORT)"

# In a second terminal while `make run` serves: an ASR session in a bundled world, with progress
# and a summary; exits non-zero unless the session succeeds. `make demo WORLD=story_1`.
WORLD ?= story_1_all_in_schrank
SEED ?= 1
demo:
	@python3 scripts/demo.py --server "http://$(HOST):$(PORT)" --world "$(WORLD)" --seed "$(SEED)"

bench: build
	$(BUILD_DIR)/bin/bench_recognition data
	$(BUILD_DIR)/bin/bench_prediction data
	$(BUILD_DIR)/bin/bench_prediction_accuracy data
	$(BUILD_DIR)/bin/bench_nbv data
	$(BUILD_DIR)/bin/bench_sessions data
	$(BUILD_DIR)/bin/bench_session_matrix data
	$(BUILD_DIR)/bin/bench_topology data
	$(BUILD_DIR)/bin/bench_topology data --sweep
	$(BUILD_DIR)/bin/bench_topology data --weights
	python3 bench/bench_streams.py --server $(BUILD_DIR)/bin/asr-server --manifest data/demo-data.txt
	python3 bench/bench_load.py --server $(BUILD_DIR)/bin/asr-server --manifest data/demo-data.txt
	python3 bench/bench_hostile.py --server $(BUILD_DIR)/bin/asr-server --manifest data/demo-data.txt
	/usr/bin/python3 bench/bench_fleet.py --server $(BUILD_DIR)/bin/asr-server --manifest data/demo-data.txt

# libFuzzer targets (tests/fuzz) built with clang, ASan and UBSan in build-fuzz/, each run for
# FUZZ_SECONDS; findings land in build-fuzz/findings/. `make test` runs a seeded short pass.
FUZZ_SECONDS ?= 300
fuzz: deps
	bash scripts/fuzz.sh $(FUZZ_SECONDS)

# SIGKILLs at random points (seeded) during imports, learning and sessions; CRASH_ROUNDS kills.
CRASH_ROUNDS ?= 100
crash-test: build
	/usr/bin/python3 tests/crash/crash_test.py --server $(BUILD_DIR)/bin/asr-server --data data --rounds $(CRASH_ROUNDS) --seed $(SEED)

# Builds the Dockerfile with podman on a locally made Debian 12 base and runs the image (no
# registry needed; a few minutes). Not part of make test.
docker-check:
	bash scripts/docker-check.sh

lint: contract-tools
	$(REDOCLY) lint api_spec/openapi.yaml api_spec/robot-protocol.yaml
	$(SPECTRAL) lint --ruleset api_spec/.spectral.yaml api_spec/openapi.yaml
	clang-format --dry-run --Werror $$(git ls-files '*.cpp' '*.hpp')

format:
	clang-format -i $$(git ls-files '*.cpp' '*.hpp')

clean:
	rm -rf $(BUILD_DIR)
