"""The benchmarks: one module per ``hydro bench`` sub-command (:mod:`hydro.bench.cli` registers them all).

``plant``, ``closed_loop``, ``impedance``, ``force``: the plant and the in-process loops; ``graph``: the node
graph's speed and punctuality; ``faults``: faults injected into a running graph; ``wire``: one chain
message's codec; ``bag_write`` and ``recorder_kill``: recording. Beside them, what the benches measure
a realtime graph with: :mod:`hydro.bench.stall_analysis` (the chain's stalls from the records the nodes
write through :mod:`hydro.base.stalls`) and :mod:`hydro.bench.hostprobe` (the moments a CPU ran none of the
machine's threads). The runtime they measure is :mod:`hydro.graph` and :mod:`hydro.loops`; the thesis's
studies are :mod:`hydro.studies`.
"""
