r"""Cross-checks of the clearance simulators against an independent multibody code, Exudyn.

Each script builds the package's mechanism (the offset slider-crank with radial clearance at the crank-coupler
joint A, Kelvin-Voigt contact) as an Exudyn model with Exudyn's own elements and integrator, runs it from the
same start as the package's simulator, and compares the contact force at A (its trace and the contact-loss
statistics) and, for the flexible model, the coupler's midspan deflection:

* :mod:`validation.exudyn_rigid`: :func:`clearance_env.rigid.simulate_rigid` (compiled DOPRI5, contact
  transitions located as events) against Exudyn rigid bodies and point masses with ideal joints and the
  clearance joint as a user-function connector, integrated by generalized-alpha at fixed steps; the four
  reference designs, a step-halving convergence study and an integrator-settings study. Package model:
  ``docs/models/rigid.md``.
* :mod:`validation.exudyn_flexible`: :func:`clearance_env.flexible.simulate_flexible` (linear KED beam
  elements, generalized-alpha with error control) against Exudyn's geometrically exact ANCF cable elements
  for the coupler (and, in a second comparison, the crank), with the ideal joint and with the clearance;
  element and step convergence studies, the package's own convergence and the causes of the remaining
  differences. Package model: ``docs/models/flexible.md``.
* :mod:`validation.exudyn_counterweight`: counterweighted designs (the robust design of
  ``examples/paper.toml``, the seed's margin-1.4 design) at their worst operating points, the flexible model
  of :mod:`validation.exudyn_flexible` with both links flexible and the counterweight on a rigid arm at the
  coupler's A node; the Exudyn step halved and the meshes doubled; a speed scan across a narrow dip.
* :mod:`validation.exudyn_four_bar`: the crank-rocker four-bar of ``examples/four_bar.toml`` with clearance
  at A (crank-coupler), rigid links, ideal joints at O2, B and O4, optional coupler counterweight:
  :func:`clearance_env.rigid.simulate_rigid` on ``Scenario(mechanism=FourBar(...))`` against Exudyn rigid
  bodies; first, with every joint ideal, Exudyn's reactions at A, B and O4 against a closed-form inverse
  dynamics coded in the script (two-circle positions, differentiated loop equations, Newton-Euler per
  link), which fixes the reaction sign convention.
* :mod:`validation.exudyn_flexible_four_bar`: the same four-bar with flexible links, Exudyn's ANCF cable elements
  for the coupler (and the rocker), the crank rigid, joint A ideal or with the clearance: the force at A and the
  links' midspan deflections; checked against the package's rigid four-bar in the stiff limit (E x 1e4), against
  the quasi-static deflection of a pinned-pinned beam under its d'Alembert load, and against
  ``simulate_flexible`` with ``FlexibleLinks(flexible=...)`` where the package has a flexible four-bar;
  convergence with the step halved and the elements doubled.
* :mod:`validation.exudyn_two_joint`: clearance at A and B at once (the slider-crank's crank and wrist pins, the
  four-bar's crank and coupler-rocker pins), :func:`clearance_env.rigid_multi.simulate_rigid_multi` against the
  Exudyn models of the two scripts above with a Kelvin-Voigt connector at each of the two joints; per joint the
  loss counts, first-loss angles, force extremes and force traces; the step-sensitive (chaotic) cases compared
  by their statistics over long runs.
* :mod:`validation.common`: what the scripts share: the contact law as Exudyn evaluates it and its check
  against :mod:`clearance_env.contact` (``docs/models/contact.md``), the nominal start state, the Exudyn
  building blocks (rigid crank, slider, pinned point mass, clearance connector), the solver settings, the
  trace comparison and the report helpers.

How to run (from the repository root, in a venv with the optional extras ``validate`` and ``plot``,
``pip install -e ".[validate,plot]"``)::

    python -m validation.exudyn_rigid       # writes results/exudyn_rigid_comparison.{md,png}
    python -m validation.exudyn_flexible    # writes results/exudyn_flexible_comparison.{md,png}
    python -m validation.exudyn_counterweight  # writes results/exudyn_counterweight_comparison.{md,png}
    python -m validation.exudyn_four_bar       # writes results/exudyn_four_bar_comparison.{md,png}
    python -m validation.exudyn_two_joint      # writes results/exudyn_two_joint_comparison.{md,png}
    python -m validation.exudyn_flexible_four_bar  # writes results/exudyn_flexible_four_bar_comparison.{md,png}

Each takes several minutes on a 2-core machine; ``--help`` lists the options (designs, crank speed, run
length, Exudyn steps, ``--no-write`` to print only). ``tests/validation`` builds both Exudyn models for the
reference scenario and checks a short run of each against the package, the counterweight model too (skipped
when Exudyn is not installed).
"""
