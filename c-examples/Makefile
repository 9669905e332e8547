# The C and C++ examples, built against the header in ../include and the
# librsa.so that cargo built.
#
#   cargo build --release && make -C c-examples && make -C c-examples run ARGS=grid
#   make LIBDIR=../target/debug            # against a debug build
#
# The programs and a librsa.so.0 link (the soname they record) go to
# BUILD, inside cargo's target folder by default, and find the library
# beside themselves ($ORIGIN), so they run without LD_LIBRARY_PATH.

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

EXAMPLES := $(BUILD)/minimal $(BUILD)/probe_grid $(BUILD)/spdtrace

.PHONY: all run clean

all: $(EXAMPLES) $(BUILD)/librsa.so.0

$(BUILD):
	mkdir -p $@

$(BUILD)/librsa.so.0: $(LIBDIR)/librsa.so | $(BUILD)
	ln -sf $(abspath $(LIBDIR))/librsa.so $@

$(BUILD)/spdtrace: spdtrace.c $(SPD_SRC) $(SPD_HDR) $(INCDIR)/rsa.h $(LIBDIR)/librsa.so | $(BUILD)
	$(CC) $(CFLAGS) $(SPDFLAGS) -pthread -I$(INCDIR) -o $@ spdtrace.c $(SPD_SRC) $(LDLIBS)

$(BUILD)/%: %.c $(INCDIR)/rsa.h $(LIBDIR)/librsa.so | $(BUILD)
	$(CC) $(CFLAGS) -I$(INCDIR) -o $@ $< $(LDLIBS)

run: all
	$(BUILD)/minimal $(ARGS)

clean:
	rm -f $(EXAMPLES) $(BUILD)/librsa.so.0
