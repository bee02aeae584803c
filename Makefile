# Two entry points: `make demo` (the main job) and `make test` (every test). Both bootstrap first.
.PHONY: demo test bootstrap

bootstrap:
	@tools/bootstrap

demo: bootstrap
	@tools/ws-env tools/demo

test: bootstrap
	@tools/ws-env tools/run-tests
