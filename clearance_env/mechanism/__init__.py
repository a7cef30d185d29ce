"""Mechanisms as data: descriptions of planar linkages, compiled to arrays for the kernels (docs: models/linkage).

* :mod:`~clearance_env.mechanism.description`: ``Body``, ``Revolute``, ``Slider``, ``Driver``, ``Linkage``;
* :mod:`~clearance_env.mechanism.factories`: the slider-crank, four-bar, inverted slider-crank and Watt six-bar;
* :mod:`~clearance_env.mechanism.compiled`: ``compile_mechanism`` and the ``CompiledMechanism`` arrays;
* :mod:`~clearance_env.mechanism.general`: the general kernels (Newton, multipliers, ``joint_terms``);
* :mod:`~clearance_env.mechanism.four_bar`: the four-bar's closed form;
* :mod:`~clearance_env.mechanism.analysis`: ``nominal_solution``, ``joint_inertia``, ``joint_load_and_rate``.

The package imports nothing itself, so that :mod:`clearance_env.params` may import a submodule without a cycle.
"""
