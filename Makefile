# IMAP on ROS 2 Jazzy. `make setup` once (idempotent), then `make test`; `source env.sh` for a shell.
SHELL := /bin/bash
.PHONY: setup test demo lock clean

setup:
	@bash tools/setup.sh

test: setup
	@bash tools/test.sh $(PYTEST_ARGS)

demo: setup
	@bash tools/demo.sh $(ARGS)

# Re-resolve requirements.in into the full lock requirements.txt (needs network to PyPI).
lock:
	@bash tools/lock.sh

clean:
	rm -rf ros_ws/build ros_ws/install ros_ws/log
