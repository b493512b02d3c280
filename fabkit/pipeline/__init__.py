"""The Makefile-style pipeline: an engine that plans and runs stages over a cache, and the build around it.

* :mod:`~fabkit.pipeline.runner`: ``build``, ``build_many`` and ``clean``, the
  Python face of ``fabkit build`` and ``fabkit clean``;
* :mod:`~fabkit.pipeline.cache`: the content-addressed artifact store;
* :mod:`~fabkit.pipeline.publish` and :mod:`~fabkit.pipeline.printfolder`:
  prints/NAME/ written as a whole, under a lock, with a build record;
* :mod:`~fabkit.pipeline.folders`: the folders a build writes, checked first.

The stages know nothing of it: they return artifacts, and the files of the
``make`` targets other than ``print`` travel in them
(:func:`fabkit.artifact.files_artifact`).
"""
