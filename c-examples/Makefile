# The C and C++ examples, built against the header in ../include and the
# librsa.so that cargo built.
#
#   cargo build --release && make -C c-examples && make -C c-examples run ARGS=grid
#   make LIBDIR=../target/debug            # against a debug build
#
# The programs and a librsa.so.0 link (the soname they record) go to
# BUILD, inside cargo's target folder by default, and find the library
# beside themselves ($ORIGIN), so they run without LD_LIBRARY_PATH.
#
# embree_trace is built only where Embree 3's headers are found
# (Debian: apt-get install libembree-dev). The others need a C99 and a
# C++17 compiler and pthreads. CMakeLists.txt builds the same programs
# against an installed librsa (find_package(rsa)).

CC       ?= cc
CXX      ?= c++
WARN     := -Wall -Wextra -Werror -pedantic
CFLAGS   ?= -std=c99 $(WARN) -O2 -g
CXXFLAGS ?= -std=c++17 $(WARN) -O2 -g
# The SPD tracers compute their rays bit for bit as the Rust procedure
# does: no fused multiply-add contraction.
SPDFLAGS := -ffp-contract=off
INCDIR   ?= ../include
LIBDIR   ?= ../target/release
BUILD    ?= $(LIBDIR)/c-examples
ARGS     ?=
LDLIBS   := -L$(LIBDIR) -lrsa -lm -Wl,-rpath,'$$ORIGIN'

SPD_SRC  := spd/nff.c spd/prims.c spd/whitted.c spd/render.c spd/ppm.c spd/cli.c
SPD_HDR  := $(wildcard spd/*.h)

EMBREE_FOUND := $(shell printf '\043include <embree3/rtcore.h>\n' | $(CC) -E -x c - >/dev/null 2>&1 && echo yes)

EXAMPLES := $(BUILD)/minimal $(BUILD)/probe_grid $(BUILD)/user_geometry $(BUILD)/spdtrace $(BUILD)/cpp_example
ifeq ($(EMBREE_FOUND),yes)
EXAMPLES += $(BUILD)/embree_trace $(BUILD)/rsa_vs_embree
else
$(info c-examples: embree_trace and rsa_vs_embree skipped: no <embree3/rtcore.h> (Debian: apt-get install libembree-dev))
endif

.PHONY: all run clean

all: $(EXAMPLES) $(BUILD)/librsa.so.0

$(BUILD):
	mkdir -p $@

$(BUILD)/librsa.so.0: $(LIBDIR)/librsa.so | $(BUILD)
	ln -sf $(abspath $(LIBDIR))/librsa.so $@

$(BUILD)/spdtrace: spdtrace.c $(SPD_SRC) $(SPD_HDR) $(INCDIR)/rsa.h $(LIBDIR)/librsa.so | $(BUILD)
	$(CC) $(CFLAGS) $(SPDFLAGS) -pthread -I$(INCDIR) -o $@ spdtrace.c $(SPD_SRC) $(LDLIBS)

# Embree itself, no librsa: the same tracer side by side.
$(BUILD)/embree_trace: embree_trace.c $(SPD_SRC) $(SPD_HDR) | $(BUILD)
	$(CC) $(CFLAGS) $(SPDFLAGS) -pthread -o $@ embree_trace.c $(SPD_SRC) -lembree3 -lm

# librsa and Embree side by side, each called as C programs call it.
$(BUILD)/rsa_vs_embree: rsa_vs_embree.c $(INCDIR)/rsa.h $(LIBDIR)/librsa.so | $(BUILD)
	$(CC) $(CFLAGS) -I$(INCDIR) -o $@ $< $(LDLIBS) -lembree3

$(BUILD)/cpp_example: cpp_example.cpp $(INCDIR)/rsa.h $(LIBDIR)/librsa.so | $(BUILD)
	$(CXX) $(CXXFLAGS) -pthread -I$(INCDIR) -o $@ $< $(LDLIBS)

$(BUILD)/%: %.c $(INCDIR)/rsa.h $(LIBDIR)/librsa.so | $(BUILD)
	$(CC) $(CFLAGS) -I$(INCDIR) -o $@ $< $(LDLIBS)

run: all
	$(BUILD)/minimal $(ARGS)

clean:
	rm -f $(EXAMPLES) $(BUILD)/embree_trace $(BUILD)/rsa_vs_embree $(BUILD)/librsa.so.0
