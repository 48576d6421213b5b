# gptpolicy: one-command set-up. `make demo` and `make test` install what they need.
SHELL := /bin/bash
BUILD_DIR ?= build
FUZZ_DIR ?= build-fuzz
JOBS ?= $(shell nproc)
BUILD_TYPE ?= RelWithDebInfo
FUZZ_RUNS ?= 1000000

# Debian 12 packages the build and tests need (ARCHITECTURE.md, "Dependencies").
DEB_PACKAGES := build-essential cmake pkg-config \
  libeigen3-dev nlohmann-json3-dev libcli11-dev \
  liburdfdom-dev liborocos-kdl-dev libtinyxml-dev libtinyxml2-dev \
  libmujoco-dev libqhull-dev libosmesa6-dev \
  libjpeg62-turbo-dev libpng-dev ffmpeg \
  libcurl4-openssl-dev libcpp-httplib-dev libssl-dev zlib1g-dev libbrotli-dev \
  libgtest-dev libgmock-dev libbenchmark-dev \
  libsqlite3-dev libfcl-dev libboost-dev chromium jq \
  munge slurmctld slurmd slurm-client
FUZZ_PACKAGES := clang libclang-rt-14-dev

.PHONY: all deps fuzz-deps build test demo demo-protocol bench oracle fuzz format clean

# The tasks' own references (docs/tasks.md) are cached under the build tree when run from here.
export GPTPOLICY_CACHE_DIR ?= $(abspath $(BUILD_DIR))/cache

all: build

# Installs only what is missing; runs apt-get update once, only when it must install.
deps:
	@missing=$$(for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:" $$missing; \
	  SUDO=$$( [ $$(id -u) -eq 0 ] || echo sudo ); \
	  $$SUDO apt-get update && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y $$missing; \
	else echo "Debian packages: all present"; fi

fuzz-deps:
	@$(MAKE) --no-print-directory deps DEB_PACKAGES="$(FUZZ_PACKAGES)"

build: deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE)
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

# The default job: one simulated arrange_t_shape episode with the built-in scripted policy.
demo: build
	$(BUILD_DIR)/bin/gptpolicy run --task arrange_t_shape --seed 0 --context goal_image --policy scripted

# The protocol on sample model replies (what `make demo` showed before the episode runner).
demo-protocol: build
	./scripts/demo.sh $(BUILD_DIR)/bin/gptpolicy

# Medians of 5 repetitions; bench_startup times the real binary's start-up (20 runs each).
bench: build
	@for b in $(BUILD_DIR)/bin/bench_*; do echo "== $$b"; $$b --benchmark_repetitions=5 --benchmark_report_aggregates_only=true; done

# Scripted-oracle success of every task on seeds 0-19 (YAM, then ARX X5), noop beside it.
oracle: build
	@status=0; for r in yam arx_x5; do \
	  GPTPOLICY_BIN=$(BUILD_DIR)/bin/gptpolicy ./scripts/oracle_success.sh --robot $$r || status=1; \
	done; exit $$status

# libFuzzer targets (clang, built only here): the parsers of untrusted input (replies, the three
# API responses, context files, task files), FUZZ_RUNS executions each, from fuzz/corpus/<name>.
FUZZERS := reply openai_responses openai_chat anthropic keyframe_reply demo_json action_log_jsonl action_log_csv task_input task_spec plan safety_settings triangulation_input mcp_message robot_profile bridge_message
fuzz: fuzz-deps deps
	CC=clang CXX=clang++ cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGPTPOLICY_FUZZ=ON
	cmake --build $(FUZZ_DIR) -j $(JOBS) --target $(addprefix fuzz_,$(FUZZERS))
	@set -e; for f in $(FUZZERS); do \
	  mkdir -p $(FUZZ_DIR)/corpus/$$f && cp -n fuzz/corpus/$$f/* $(FUZZ_DIR)/corpus/$$f/ 2>/dev/null || true; \
	  echo "== fuzz_$$f"; \
	  $(FUZZ_DIR)/bin/fuzz_$$f -runs=$(FUZZ_RUNS) -max_len=65536 -rss_limit_mb=2048 -timeout=10 \
	    -print_final_stats=1 $(FUZZ_DIR)/corpus/$$f; \
	done

format:
	clang-format -i $$(git ls-files '*.cpp' '*.hpp')

clean:
	rm -rf $(BUILD_DIR) $(FUZZ_DIR)
