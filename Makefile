.PHONY: test throughput evaluate bench
test:        ## every test, from a fresh clone
	bash scripts/test.sh
throughput:  ## physics/throughput figures, ends with a JSON line
	cargo run --release -p pead-sim --example throughput
evaluate:    ## fixed-K̂ controller over 1000 episodes + constant-gain sweep
	cargo run --release -p pead-sim --example evaluate -- --preset paper --episodes 1000
bench:       ## criterion benchmarks
	cargo bench -p pead-sim
