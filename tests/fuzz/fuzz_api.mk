# tests/fuzz/fuzz_api.mk: the API fuzzer (tests/fuzz/fuzz_api.c), included by the top-level Makefile.
#   make fuzz-api [FUZZ_SECONDS=60]   libFuzzer (clang) with AddressSanitizer and UBSan, over the
#                                     core built from source; a crash leaves its input in
#                                     $(BUILD)/fuzz-api/ (replay: $(BUILD)/fuzz-api/fuzz_api FILE)
#   make fuzz-api-standalone          the same program as its own seeded random driver (any C99
#                                     compiler with ASan and UBSan, e.g. CC=gcc): FUZZ_API_SEED, FUZZ_SECONDS
# Seeds: tests/fuzz/api-corpus (one program per sequence of the 0.3 contracts, written by its
# make_seeds.py) is copied into the corpus; the standalone driver replays them first.
# (`make fuzz` is the scene-loader fuzzer.)

FUZZ_API_DIR  ?= $(BUILD)/fuzz-api
FUZZ_API_SEED ?= 1
FUZZ_API_SAN  := -std=c99 -g -O1 -ffp-contract=off -fno-omit-frame-pointer -fsanitize=address,undefined \
                 -fno-sanitize-recover=all -Iinclude -Isrc

.PHONY: fuzz-api fuzz-api-standalone
fuzz-api:
	@mkdir -p $(FUZZ_API_DIR)/corpus
	cp $(filter-out %.py,$(wildcard tests/fuzz/api-corpus/*)) $(FUZZ_API_DIR)/corpus/
	$(FUZZ_CC) $(FUZZ_API_SAN) -fsanitize=fuzzer -o $(FUZZ_API_DIR)/fuzz_api tests/fuzz/fuzz_api.c $(CORE_SRC) -lm
	ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 $(FUZZ_API_DIR)/fuzz_api -max_total_time=$(FUZZ_SECONDS) \
	  -max_len=4096 -timeout=20 -rss_limit_mb=2048 -print_final_stats=1 \
	  -artifact_prefix=$(FUZZ_API_DIR)/ $(FUZZ_API_DIR)/corpus

fuzz-api-standalone:
	@mkdir -p $(FUZZ_API_DIR)
	$(CC) $(FUZZ_API_SAN) -DFUZZ_API_STANDALONE -o $(FUZZ_API_DIR)/fuzz_api_standalone tests/fuzz/fuzz_api.c $(CORE_SRC) -lm
	$(FUZZ_API_DIR)/fuzz_api_standalone $(filter-out %.py,$(wildcard tests/fuzz/api-corpus/*))
	$(FUZZ_API_DIR)/fuzz_api_standalone $(FUZZ_API_SEED) $(FUZZ_SECONDS)
