# LinuxCNC kinematics modules for the Gough-Stewart platform and the Delta on the C of
# `pkmc emit-c`, compiled against LinuxCNC's real headers (fetched by ./fetch-headers.sh).
#   make            # build/pkmkins_gough_stewart.so, build/pkmkins_delta.so
PKMC ?= cargo run -q -p pkmc --
CC ?= cc
INC := $(shell ./fetch-headers.sh build/linuxcnc)
CFLAGS ?= -std=gnu99 -O2 -Wall -Wextra -Wno-unused-parameter
MODFLAGS = -fPIC -DRTAPI -DUSPACE -D_GNU_SOURCE -I$(INC) -Ibuild

all: build/pkmkins_gough_stewart.so build/pkmkins_delta.so

build/%.c build/%.h: ../../robots/%.robot
	$(PKMC) emit-c $< --out build

build/pkmkins_gough_stewart.so: pkmkins.c build/gough_stewart.c build/gough_stewart.h
	$(CC) $(CFLAGS) $(MODFLAGS) -shared -DPKM_GOUGH_STEWART pkmkins.c build/gough_stewart.c -lm -o $@

build/pkmkins_delta.so: pkmkins.c build/delta.c build/delta.h
	$(CC) $(CFLAGS) $(MODFLAGS) -shared -DPKM_DELTA pkmkins.c build/delta.c -lm -o $@

clean:
	rm -rf build

.PHONY: all clean
