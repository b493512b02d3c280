"""Printability checks, pictures and the report of a print.

Modules, in the order data flows:

* :mod:`~fabkit.report.limits`: printer profiles and materials resolved with overrides; thresholds;
* :mod:`~fabkit.report.meshdata`: :class:`PrintMesh`, the mesh the checks share;
* ``check_*``: one module per family of checks (topology, walls, layers, placement, material, fidelity);
* :mod:`~fabkit.report.checks`: the registry and :func:`run_checks`;
* :mod:`~fabkit.report.validate`: the validate stage's work;
* :mod:`~fabkit.report.render`: off-screen pictures (pyvista);
* :mod:`~fabkit.report.html` and :mod:`~fabkit.report.summary`: report.html and the terminal table;
* :mod:`~specimens`: known-good and known-bad prints to try the checks on.

Nothing here is imported by the stage modules at load time.
"""
