"""The scenario file's reader, by concern (the public face is :mod:`tetherflow.scenario_file`, which re-exports it).

- :mod:`tetherflow.files.scenario`: the file as a whole (top-level keys, the order of the sections, the
  :class:`~tetherflow.files.scenario.ScenarioFile` it becomes, ``load``/``loads``/``parse``);
- :mod:`tetherflow.files.core`: the core sections ``[fluid]``, ``[cell]``, ``[flow]``, ``[tether]``,
  ``[forces]`` and ``[numerics]`` (``[bond]`` is :func:`tetherflow.toml_values.bond_table`);
- :mod:`tetherflow.files.sections`: the registry of the other sections (``[adhesion]``, whose parser lives in
  :mod:`tetherflow.adhesion.file` and is imported only when a file has that table);
- :mod:`tetherflow.files.fitbond`: ``[bond] file = "fit.toml"``, the bond of a fit file;
- :mod:`tetherflow.files.template`: the commented example that ``tetherflow init`` writes.

Every value is read by :mod:`tetherflow.toml_values`, the one typed reader of TOML values. Importing this package
imports none of its modules.
"""
