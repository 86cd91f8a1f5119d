"""Layer 4: paths -> maps -> search -> objectives -> timing -> motion -> strategies -> task.

The sub-packages, in their import order (``tests/test_layers.py`` enforces it): ``paths`` (the
Cartesian tool paths T(s) and their spec), ``maps`` (feasible (s, Ψ) maps, the sweep,
connectivity, blocking causes, arm-angle arithmetic), ``search`` (the OMPL search for Ψ(s)),
``objectives`` (the score of a Ψ(s) and its kernels), ``timing`` (q(s), toppra, the trajectory,
the final check), ``motion`` (free motions in joint space, reach goals), ``strategies`` (one per
objective: ``length``, ``margin``, ``feasible``, and ``follow``, which follows one path) and
``task`` (a whole task, segment after segment).
"""
