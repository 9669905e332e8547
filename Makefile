# Build and install librsa the way C libraries are installed:
#
#   make                                   # cargo build --release --lib --no-default-features
#   make install PREFIX=$HOME/.local       # no root needed when PREFIX is writable
#   make install PREFIX=/usr DESTDIR=/tmp/stage   # staging for a package
#   make uninstall PREFIX=...
#
# installs
#   $(LIBDIR)/librsa.so.$(VERSION), librsa.so.$(MAJOR) -> it, librsa.so -> that
#   $(LIBDIR)/librsa.a
#   $(INCLUDEDIR)/rsa.h
#   $(LIBDIR)/pkgconfig/rsa.pc             # pkg-config --cflags --libs rsa
#   $(LIBDIR)/cmake/rsa/rsaConfig.cmake    # find_package(rsa): rsa::rsa, rsa::rsa_static
#   $(LIBDIR)/cmake/rsa/rsaConfigVersion.cmake
#
# The version comes from Cargo.toml; the .pc and CMake files name the
# final PREFIX (DESTDIR only stages the files). PROFILE=dev installs the
# debug build (what `cargo test` builds) instead of the release one.

CARGO      ?= cargo
PREFIX     ?= /usr/local
LIBDIR     ?= $(PREFIX)/lib
INCLUDEDIR ?= $(PREFIX)/include
DESTDIR    ?=
PROFILE    ?= release

VERSION := $(shell sed -n 's/^version *= *"\([^"]*\)".*/\1/p' Cargo.toml | head -n 1)
MAJOR   := $(word 1,$(subst ., ,$(VERSION)))
# Where cargo puts its output (honours CARGO_TARGET_DIR and .cargo/config).
TARGET_DIR := $(shell $(CARGO) metadata --format-version 1 --no-deps 2>/dev/null | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')
ifeq ($(TARGET_DIR),)
TARGET_DIR := target
endif
BUILT := $(TARGET_DIR)/$(if $(filter dev,$(PROFILE)),debug,$(PROFILE))
# What a program linking librsa.a needs besides (rustc --print native-static-libs)
STATIC_LIBS := -lgcc_s -lutil -lrt -lpthread -lm -ldl -lc

.PHONY: all build install uninstall

all: build

build:
	@test -n "$(VERSION)" || { echo "Makefile: no version in Cargo.toml" >&2; exit 1; }
	$(CARGO) build --lib --no-default-features --profile $(PROFILE)

install: build
	install -d $(DESTDIR)$(LIBDIR) $(DESTDIR)$(INCLUDEDIR) $(DESTDIR)$(LIBDIR)/pkgconfig $(DESTDIR)$(LIBDIR)/cmake/rsa
	install -m 755 $(BUILT)/librsa.so $(DESTDIR)$(LIBDIR)/librsa.so.$(VERSION)
	ln -sf librsa.so.$(VERSION) $(DESTDIR)$(LIBDIR)/librsa.so.$(MAJOR)
	ln -sf librsa.so.$(MAJOR) $(DESTDIR)$(LIBDIR)/librsa.so
	install -m 644 $(BUILT)/librsa.a $(DESTDIR)$(LIBDIR)/librsa.a
	install -m 644 include/rsa.h $(DESTDIR)$(INCLUDEDIR)/rsa.h
	sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@LIBDIR@|$(LIBDIR)|g' -e 's|@INCLUDEDIR@|$(INCLUDEDIR)|g' \
	    -e 's|@VERSION@|$(VERSION)|g' -e 's|@STATIC_LIBS@|$(STATIC_LIBS)|g' \
	    cmake/rsa.pc.in > $(DESTDIR)$(LIBDIR)/pkgconfig/rsa.pc
	sed -e 's|@LIBDIR@|$(LIBDIR)|g' -e 's|@INCLUDEDIR@|$(INCLUDEDIR)|g' -e 's|@VERSION@|$(VERSION)|g' \
	    -e 's|@MAJOR@|$(MAJOR)|g' -e 's|@STATIC_LIBS@|$(STATIC_LIBS)|g' \
	    cmake/rsaConfig.cmake.in > $(DESTDIR)$(LIBDIR)/cmake/rsa/rsaConfig.cmake
	sed -e 's|@VERSION@|$(VERSION)|g' -e 's|@MAJOR@|$(MAJOR)|g' \
	    cmake/rsaConfigVersion.cmake.in > $(DESTDIR)$(LIBDIR)/cmake/rsa/rsaConfigVersion.cmake

uninstall:
	rm -f $(DESTDIR)$(LIBDIR)/librsa.so.$(VERSION) $(DESTDIR)$(LIBDIR)/librsa.so.$(MAJOR) \
	      $(DESTDIR)$(LIBDIR)/librsa.so $(DESTDIR)$(LIBDIR)/librsa.a $(DESTDIR)$(INCLUDEDIR)/rsa.h \
	      $(DESTDIR)$(LIBDIR)/pkgconfig/rsa.pc $(DESTDIR)$(LIBDIR)/cmake/rsa/rsaConfig.cmake \
	      $(DESTDIR)$(LIBDIR)/cmake/rsa/rsaConfigVersion.cmake
	-rmdir $(DESTDIR)$(LIBDIR)/cmake/rsa
