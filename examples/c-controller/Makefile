# The H4 redundant controller in plain C: the robot's C from `pkmc emit-c`, then one program.
#   make          # build/h4.h, build/h4.c and ./controller
#   make run      # replays trace.txt (1000 periods at 1 kHz) and prints the torques
PKMC ?= cargo run -q -p pkmc --
CC ?= cc
CFLAGS ?= -std=c99 -O2 -Wall -Wextra -Wpedantic

controller: controller.c build/h4.c build/h4.h
	$(CC) $(CFLAGS) -Ibuild controller.c build/h4.c -lm -o $@

build/h4.c build/h4.h: ../../robots/h4.robot
	$(PKMC) emit-c ../../robots/h4.robot --out build

run: controller
	./controller < trace.txt

clean:
	rm -rf build controller

.PHONY: run clean
