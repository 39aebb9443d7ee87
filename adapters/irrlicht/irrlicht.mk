# drape: the Irrlicht adapter and its headless engine test (included by the top-level Makefile).
#   make engine-test   installs libirrlicht-dev, xvfb and xauth with apt-get when missing, builds
#                      samples/irrlicht_flag with g++ against Debian's Irrlicht and runs it under
#                      xvfb-run; the program checks the mesh buffer against the surface, Irrlicht's
#                      culling against the winding, and the screenshot against the projected cloth;
#                      then samples/scenes/cape.json, whose colliders it draws and checks as well.
# The C++ files are not in adapters/*/*.c, so the C libraries never depend on Irrlicht.

IRR_CXX        ?= g++
IRR_BUILD      := $(BUILD)/irrlicht
IRR_ITERATIONS ?= 1500
IRR_DRIVERS    ?= burnings software
IRR_COLLIDER_SCENE      ?= samples/scenes/cape.json
IRR_COLLIDER_ITERATIONS ?= 3000
IRR_COLLIDER_TRAVEL     ?= 0.1
# Debian's libirrlicht-dev ships no pkg-config file; use one where a system has it.
IRR_CFLAGS      = $(shell pkg-config --cflags irrlicht 2>/dev/null || echo -isystem /usr/include/irrlicht)
IRR_LIBS        = $(shell pkg-config --libs irrlicht 2>/dev/null || echo -lIrrlicht)
IRR_WARN       := -Wall -Wextra -pedantic -Wshadow -Wconversion -Wno-sign-conversion
ifeq ($(WERROR),1)
IRR_WARN       += -Werror
endif
IRR_CXXFLAGS    = -std=c++11 $(OPT) -g -ffp-contract=off -fno-math-errno $(IRR_WARN) -Iinclude -Iadapters/irrlicht \
                  $(IRR_CFLAGS) $(BASE_SAN)
ifeq ($(SANITIZE),1)
BASE_SAN       := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
endif

.PHONY: engine-test irrlicht-deps irrlicht-flag

irrlicht-deps:
	@need=""; \
	[ -f /usr/include/irrlicht/irrlicht.h ] || need="$$need libirrlicht-dev"; \
	command -v xvfb-run >/dev/null 2>&1 || need="$$need xvfb"; \
	command -v xauth >/dev/null 2>&1 || need="$$need xauth"; \
	command -v $(IRR_CXX) >/dev/null 2>&1 || need="$$need g++"; \
	if [ -n "$$need" ]; then \
	  echo "engine-test: installing$$need with apt-get"; \
	  if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO=sudo; fi; \
	  $$SUDO apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$need >/dev/null || exit 1; \
	fi

$(IRR_BUILD)/%.o: %.cpp adapters/irrlicht/drape_irrlicht.h $(wildcard include/drape/*.h) | irrlicht-deps
	@mkdir -p $(dir $@)
	$(IRR_CXX) $(IRR_CXXFLAGS) -c $< -o $@

$(IRR_BUILD)/irrlicht_flag: $(IRR_BUILD)/samples/irrlicht_flag/main.o $(IRR_BUILD)/adapters/irrlicht/drape_irrlicht.o \
                            $(LIB32) | irrlicht-deps
	$(IRR_CXX) -o $@ $(filter %.o,$^) $(LIB32) $(IRR_LIBS) -lm $(LDSAN)

irrlicht-flag: $(IRR_BUILD)/irrlicht_flag

# Burning's Video (lit, Gouraud) writes the screenshot the README shows; the plain software
# driver runs the same checks.
# Then the collider scene (the cape on a capsule body that leans back by 0.12 m): every collider
# drawn by Irrlicht's nodes and followed every frame, with the collider checks.
engine-test: $(IRR_BUILD)/irrlicht_flag
	@for driver in $(IRR_DRIVERS); do \
	  shot=$(IRR_BUILD)/irrlicht_flag_$$driver.png; rm -f $$shot; \
	  echo "engine-test: $(IRR_ITERATIONS) iterations of samples/scenes/flag_wind.json, Irrlicht driver $$driver, under xvfb-run"; \
	  timeout 100 xvfb-run -a -s "-screen 0 1024x768x24" $(IRR_BUILD)/irrlicht_flag samples/scenes/flag_wind.json \
	    --iterations $(IRR_ITERATIONS) --driver $$driver --screenshot $$shot || exit 1; \
	done
	@for driver in $(IRR_DRIVERS); do \
	  shot=$(IRR_BUILD)/irrlicht_collider_$$driver.png; rm -f $$shot; \
	  echo "engine-test: $(IRR_COLLIDER_ITERATIONS) iterations of $(IRR_COLLIDER_SCENE), Irrlicht driver $$driver, under xvfb-run"; \
	  timeout 100 xvfb-run -a -s "-screen 0 1024x768x24" $(IRR_BUILD)/irrlicht_flag $(IRR_COLLIDER_SCENE) \
	    --iterations $(IRR_COLLIDER_ITERATIONS) --min-travel $(IRR_COLLIDER_TRAVEL) --driver $$driver \
	    --screenshot $$shot || exit 1; \
	done
