"""The support stage's implementation: orientation, base plate and supports.

:mod:`~fabkit.fab.support.stand` is the entry (``stand``): it turns the print
(:mod:`~fabkit.fab.support.orient`), adds the base
(:mod:`~fabkit.fab.support.base`) and the tree supports
(:mod:`~fabkit.fab.support.trees`, whose tubes and tips are
:mod:`~fabkit.fab.support.struts`), and stands the result on z = 0.
"""
