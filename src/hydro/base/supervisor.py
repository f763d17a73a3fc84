"""Who started a node: the supervisor's pid, told to every node of a graph (docs/graph.md, stopping).

A graph's supervisor (:class:`hydro.graph.processes.Graph`) sets :data:`SUPERVISOR_ENV` for each node it
starts; a node whose parent is no longer that process stops on its own, handing over what it published
(hydro_bringup.spinning).
"""

#: Environment variable naming the pid of the process that started a node: a node whose parent is no longer
#: that process stops (an orphaned lockstep chain ran flat out at SCHED_FIFO for 15 min after its supervisor
#: was killed).
SUPERVISOR_ENV = "HYDRO_SUPERVISOR_PID"
