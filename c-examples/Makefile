# The C examples, built against the header in ../include and the librsa.so
# that cargo built.
#
#   cargo build --release && make && make run ARGS=grid
#   make LIBDIR=../target/debug            # against a debug build
#
# The programs and a librsa.so.0 link (the soname they record) go to
# BUILD, inside cargo's target folder by default, and find the library
# beside themselves ($ORIGIN), so they run without LD_LIBRARY_PATH.

CC       ?= cc
CFLAGS   ?= -std=c99 -Wall -Wextra -Werror -O2 -g
INCDIR   ?= ../include
LIBDIR   ?= ../target/release
BUILD    ?= $(LIBDIR)/c-examples
ARGS     ?=

EXAMPLES := $(BUILD)/minimal $(BUILD)/probe_grid

.PHONY: all run clean

all: $(EXAMPLES) $(BUILD)/librsa.so.0

$(BUILD):
	mkdir -p $@

$(BUILD)/librsa.so.0: $(LIBDIR)/librsa.so | $(BUILD)
	ln -sf $(abspath $(LIBDIR))/librsa.so $@

$(BUILD)/%: %.c $(INCDIR)/rsa.h $(LIBDIR)/librsa.so | $(BUILD)
	$(CC) $(CFLAGS) -I$(INCDIR) -o $@ $< -L$(LIBDIR) -lrsa -lm -Wl,-rpath,'$$ORIGIN'

run: all
	$(BUILD)/minimal $(ARGS)

clean:
	rm -f $(EXAMPLES) $(BUILD)/librsa.so.0
