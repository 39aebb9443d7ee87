# drape: top-level build. `make` builds the libraries, `make test` the suites, `make run` the
# default scene. Files are discovered by folder, so a new module, test or sample needs no edit:
#   src/*.c                core (float: libdrape.a/.so; double: libdrape_f64.a)
#   adapters/*/*.c         adapters, linked into the same libraries
#   samples/common/*.c     helpers shared by the sample programs (libdrape_samples.a)
#   samples/<tool>/*.c     one program per folder: build/<tool>
#   tests/test_*.c         one CMocka suite per file; *_f64.c suites use the double build
# SANITIZE=1 builds everything into build/sanitize with AddressSanitizer and UBSan.

CC      ?= cc
CXX     ?= c++
AR      ?= ar
BUILD   ?= build
# OPT: optimisation of the samples and tests (default -O2). The core
# (src/ and adapters/, both libraries) is built with OPT_CORE, -O3 by default; `make OPT=-O0`
# sets both, `make OPT=-O0 OPT_CORE=-O3` only the samples and tests.
OPT     ?= -O2
ifneq ($(filter command line environment,$(origin OPT)),)
OPT_CORE ?= $(OPT)
else
OPT_CORE ?= -O3
endif
# ARCH: extra code-generation flags, e.g. ARCH=-march=native for AVX2 on the build machine
# (the default is the portable baseline of the compiler's target).
ARCH    ?=

# ASSERTS=0 compiles the core's internal checks (src/check.h) out with -DNDEBUG; the default keeps
# them (they sit on per-call and per-band paths, never per node), and the tests expect them.
ASSERTS ?= 1
ifeq ($(ASSERTS),0)
CORE_ASSERTS := -DNDEBUG
TEST_ASSERTS := -DDRAPE_NO_ASSERTS
endif
WARN    := -Wall -Wextra -pedantic -Wmissing-prototypes -Wstrict-prototypes -Wshadow -Wconversion \
           -Wdouble-promotion -Wno-sign-conversion
ifeq ($(WERROR),1)
WARN    += -Werror
endif
BASE    := -std=c99 $(ARCH) -g -ffp-contract=off -fno-math-errno -fPIC -Iinclude
BUILD_ROOT := $(BUILD)
ifeq ($(SANITIZE),1)
override BUILD := $(BUILD)/sanitize
BASE    += -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
LDSAN   := -fsanitize=address,undefined
endif
CFLAGS_CORE   := $(OPT_CORE) $(BASE) $(WARN) $(CORE_ASSERTS) -fvisibility=hidden -DDRAPE_BUILD_SHARED -Isrc -fno-trapping-math -fopenmp-simd -DDRAPE_SIMD_PRAGMAS
CFLAGS_SAMPLE := $(OPT) $(BASE) $(WARN) -D_POSIX_C_SOURCE=200809L
LDLIBS        := -lm -lpthread $(LDSAN)

CORE_SRC    := $(wildcard src/*.c)
ADAPTER_SRC := $(wildcard adapters/*/*.c)
COMMON_SRC  := $(wildcard samples/common/*.c)
TOOLS       := $(filter-out common bench,$(patsubst samples/%/,%,$(sort $(dir $(wildcard samples/*/*.c)))))
BENCH_SRC   := $(wildcard samples/bench/*.c)
TEST_SRC    := $(wildcard tests/test_*.c)
TEST_F64    := $(filter %_f64.c,$(TEST_SRC))
TEST_F32    := $(filter-out %_f64.c,$(TEST_SRC))

OBJ32 := $(patsubst %.c,$(BUILD)/f32/%.o,$(CORE_SRC) $(ADAPTER_SRC))
OBJ64 := $(patsubst %.c,$(BUILD)/f64/%.o,$(CORE_SRC) $(ADAPTER_SRC))
CORE_OBJ32 := $(patsubst %.c,$(BUILD)/f32/%.o,$(CORE_SRC))
COMMON_OBJ := $(patsubst %.c,$(BUILD)/f32/%.o,$(COMMON_SRC))
LIB32 := $(BUILD)/libdrape.a
LIB64 := $(BUILD)/libdrape_f64.a
LIBSO := $(BUILD)/libdrape.so
LIBSAMPLES := $(BUILD)/libdrape_samples.a
TEST_BIN := $(patsubst tests/%.c,$(BUILD)/tests/%,$(TEST_SRC))
TOOL_BIN := $(addprefix $(BUILD)/,$(TOOLS))
BENCH_BIN := $(patsubst samples/bench/%.c,$(BUILD)/bench/%,$(BENCH_SRC))

.PHONY: all test run bench clean check-core-deps check-headers check-readme check-docs cmocka sanitize
.DEFAULT_GOAL := all

all: $(LIB32) $(LIB64) $(LIBSO) $(TOOL_BIN)

$(BUILD)/f32/%.o: %.c $(wildcard include/drape/*.h src/*.h adapters/*/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_CORE) -c $< -o $@

$(BUILD)/f64/%.o: %.c $(wildcard include/drape/*.h src/*.h adapters/*/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_CORE) -DDRAPE_DOUBLE -c $< -o $@

$(BUILD)/f32/samples/%.o: samples/%.c $(wildcard include/drape/*.h samples/*/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_SAMPLE) -Isamples/common -c $< -o $@

$(LIB32): $(OBJ32)
	@mkdir -p $(dir $@)
	rm -f $@ && $(AR) rcs $@ $^

$(LIB64): $(OBJ64)
	@mkdir -p $(dir $@)
	rm -f $@ && $(AR) rcs $@ $^

$(LIBSO): $(OBJ32)
	$(CC) -shared -o $@ $^ -lm $(LDSAN)

$(LIBSAMPLES): $(COMMON_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@ && $(AR) rcs $@ $^

define TOOL_RULE
$(BUILD)/$(1): $(patsubst %.c,$(BUILD)/f32/%.o,$(wildcard samples/$(1)/*.c)) $(LIBSAMPLES) $(LIB32)
	$$(CC) -o $$@ $$(filter %.o,$$^) $(LIBSAMPLES) $(LIB32) $(LDLIBS)
endef
$(foreach tool,$(TOOLS),$(eval $(call TOOL_RULE,$(tool))))

$(BUILD)/bench/%: samples/bench/%.c $(LIBSAMPLES) $(LIB32)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_SAMPLE) -O3 -Isamples/common -o $@ $< $(LIBSAMPLES) $(LIB32) $(LDLIBS)

# Test suites: CMocka; check-install also needs pkg-config. When either is missing, `make test`
# says so and installs it (libcmocka-dev, pkg-config) with apt-get: directly as root, through
# sudo otherwise (sudo may ask for a password); with neither, it prints the command to run and stops.
.PHONY: test-tools
cmocka: test-tools
test-tools:
	@need=""; \
	printf '#include <cmocka.h>\n' | $(CC) -E -x c - >/dev/null 2>&1 || need="libcmocka-dev"; \
	command -v pkg-config >/dev/null 2>&1 || need="$${need:+$$need }pkg-config"; \
	if [ -n "$$need" ]; then \
	  echo "make: the test suites need $$need (Debian packages), which is not installed"; \
	  if ! command -v apt-get >/dev/null 2>&1; then \
	    echo "make: no apt-get here: install $$need with this system's package manager, then run make test again"; exit 1; \
	  elif [ "$$(id -u)" = 0 ]; then SUDO=; \
	  elif command -v sudo >/dev/null 2>&1; then SUDO="sudo "; \
	  else echo "make: not root and no sudo: as root, run  apt-get update && apt-get install -y $$need  then make test again"; exit 1; fi; \
	  echo "make: installing it: $${SUDO}apt-get update && $${SUDO}apt-get install -y $$need"; \
	  $${SUDO}apt-get update -qq && DEBIAN_FRONTEND=noninteractive $${SUDO}apt-get install -y -qq $$need >/dev/null \
	    || { echo "make: the install failed: run  apt-get update && apt-get install -y $$need  as root, then make test again"; exit 1; }; \
	fi

$(BUILD)/tests/%_f64: tests/%_f64.c $(wildcard tests/*.h) $(LIB64) $(LIBSAMPLES) | cmocka
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_SAMPLE) $(TEST_ASSERTS) -DDRAPE_DOUBLE -Isrc -Isamples/common -Itests -o $@ $< $(LIB64) $(LDLIBS) -lcmocka

$(BUILD)/tests/%: tests/%.c $(wildcard tests/*.h) $(LIB32) $(LIBSAMPLES) | cmocka
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_SAMPLE) $(TEST_ASSERTS) -Isamples/common -Itests -o $@ $< $(LIBSAMPLES) $(LIB32) $(LDLIBS) -lcmocka

# The core may call nothing outside this subset of the C library: no allocator, no stdio,
# no threads. nm lists the undefined symbols of every core object. Every symbol the core defines
# for other objects starts with drape_: a static link must not take a name from the game (and a
# checker that reads unprefixed names as library calls would refuse them). AddressSanitizer adds an
# __odr_asan.<name> indicator beside each global it instruments.
CORE_ALLOWED := ^(memcpy|memmove|memset|memcmp|sqrtf?|fabsf?|floorf?|ceilf?|fminf?|fmaxf?|sinf?|cosf?|atan2f?|__stack_chk_fail|_GLOBAL_OFFSET_TABLE_|__(a|ub)san_.*|__asan_.*)$$
check-core-deps: $(CORE_OBJ32)
	@defined=$$(nm --defined-only $(CORE_OBJ32) | awk 'NF==3{print $$3}' | sort -u); \
	used=$$(nm -u $(CORE_OBJ32) | awk 'NF{print $$NF}' | grep -v ':$$' | sort -u); \
	external=$$(printf '%s\n' $$used | grep -vxF "$$defined"); \
	bad=$$(printf '%s\n' $$external | grep -Ev '$(CORE_ALLOWED)' | tr '\n' ' '); \
	if [ -n "$$bad" ]; then echo "check-core-deps: the core calls outside its allowed subset: $$bad"; exit 1; fi; \
	stray=$$(nm --defined-only $(CORE_OBJ32) | awk 'NF==3 && $$2 ~ /^[TDBR]$$/ {print $$3}' | grep -v '^drape_' | grep -v '^__odr_asan\.drape_' | sort -u | tr '\n' ' '); \
	if [ -n "$$stray" ]; then echo "check-core-deps: core symbols without the drape_ prefix: $$stray"; exit 1; fi; \
	echo "check-core-deps: the core references only: $$(printf '%s ' $$external)"

# The public headers compile alone as C99 -pedantic -Werror and as C++11.
check-headers:
	@mkdir -p $(BUILD)/headers
	@for h in include/drape/*.h; do \
	  printf '#include "%s"\nint drape_header_check(void);\nint drape_header_check(void) { return 0; }\n' "$${h#include/}" > $(BUILD)/headers/check.c; \
	  $(CC) -std=c99 -pedantic -Wall -Wextra -Werror -Iinclude -c $(BUILD)/headers/check.c -o $(BUILD)/headers/c.o || exit 1; \
	  $(CC) -std=c99 -pedantic -Wall -Wextra -Werror -DDRAPE_DOUBLE -Iinclude -c $(BUILD)/headers/check.c -o $(BUILD)/headers/c.o || exit 1; \
	  cp $(BUILD)/headers/check.c $(BUILD)/headers/check.cpp; \
	  $(CXX) -std=c++11 -pedantic -Wall -Wextra -Werror -Iinclude -c $(BUILD)/headers/check.cpp -o $(BUILD)/headers/cpp.o || exit 1; \
	done; echo "check-headers: include/drape/*.h compile as C99 -pedantic and as C++11"

# The README's game-loop example (the c block after <!-- example -->) compiles and runs.
check-readme: $(LIB32)
	@mkdir -p $(BUILD)/readme
	@awk '/<!-- example -->/{on=1; next} on && /^```c/{inside=1; next} inside && /^```/{exit} inside{print}' README.md > $(BUILD)/readme/example.c
	@$(CC) $(CFLAGS_SAMPLE) -o $(BUILD)/readme/example $(BUILD)/readme/example.c $(LIB32) $(LDLIBS)
	@$(BUILD)/readme/example && echo "check-readme: the README example compiled and ran"

# The documentation cites only what the repository holds (tests/check_docs.sh says what it checks).
check-docs:
	@sh tests/check_docs.sh

test: check-core-deps check-headers check-readme check-docs check-install $(LIBSO) $(TEST_BIN) $(TOOL_BIN)
	@failed=0; passed=0; \
	for t in $(TEST_BIN); do \
	  echo "== $$t"; start=$$(date +%s); \
	  if DRAPE_BUILD=$(BUILD) $$t; then passed=$$((passed+1)); else failed=$$((failed+1)); echo "FAILED: $$t"; fi; \
	  echo "== $$t: $$(( $$(date +%s) - start )) s"; \
	done; \
	echo "suites: $$passed passed, $$failed failed"; \
	[ $$failed = 0 ]

sanitize:
	$(MAKE) SANITIZE=1 test

run: $(BUILD)/drape-run
	$(BUILD)/drape-run

clean:
	rm -rf build dist

# libFuzzer harness of the scene loader (clang): builds build/fuzz/fuzz_scene and fuzzes it for
# FUZZ_SECONDS from a fresh copy of the seed corpus (tests/fuzz/corpus, tests/fuzz/regressions and samples/scenes).
# A crash leaves its input in build/fuzz/; keep it in tests/fuzz/regressions/ as a fixture.
FUZZ_SECONDS ?= 60
FUZZ_CC      ?= clang
FUZZ_DIR     ?= build/fuzz
FUZZ_FLAGS   := -std=c99 -g -O1 -ffp-contract=off -fno-omit-frame-pointer -fsanitize=fuzzer,address,undefined \
                -fno-sanitize-recover=all -Iinclude -Isrc
.PHONY: fuzz
fuzz:
	@mkdir -p $(FUZZ_DIR)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $(FUZZ_DIR)/fuzz_scene tests/fuzz/fuzz_scene.c $(CORE_SRC) $(ADAPTER_SRC) -lm
	rm -rf $(FUZZ_DIR)/corpus && mkdir -p $(FUZZ_DIR)/corpus
	cp tests/fuzz/corpus/*.json tests/fuzz/regressions/*.json samples/scenes/*.json $(FUZZ_DIR)/corpus/
	$(FUZZ_DIR)/fuzz_scene -max_total_time=$(FUZZ_SECONDS) -max_len=65536 -timeout=20 -rss_limit_mb=4096 \
	  -artifact_prefix=$(FUZZ_DIR)/ $(FUZZ_DIR)/corpus

# Modules that need rules of their own (C++ adapters, engine samples, packaging) keep them in
# a <name>.mk file in their own folder; they may add programs to BENCH_EXTRA for `make bench`.
include $(sort $(wildcard adapters/*/*.mk samples/*/*.mk tests/*/*.mk))

bench: $(BENCH_BIN) $(BENCH_EXTRA)
	@for b in $(BENCH_BIN) $(BENCH_EXTRA); do echo "== $$b"; $$b || exit 1; done
