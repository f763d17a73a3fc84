# The two commands of the README. Each bootstraps the workspace (scripts/setup) when it is missing.
.PHONY: run test
run:
	scripts/run
test:
	scripts/test
