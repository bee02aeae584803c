# Two entry points: `make demo` (the main job) and `make test` (every test). Both bootstrap first.
#   make demo DEMO_SECONDS=120    longer demo (simulated seconds)
.PHONY: demo test bootstrap
DEMO_SECONDS ?= 60

bootstrap:
	@tools/bootstrap

demo: bootstrap
	@tools/ws-env tools/demo --seconds $(DEMO_SECONDS)

test: bootstrap
	@tools/ws-env tools/run-tests
