"""Hypothesis strategies over valid parameter ranges."""

from __future__ import annotations

from hypothesis import strategies as st

from clearance_env.params import Counterweight, Scenario, SliderCrank, preset


@st.composite
def scenarios(draw: st.DrawFn) -> Scenario:
    l2 = draw(st.floats(0.02, 0.10))
    s = draw(st.floats(-0.06, 0.06))
    l3 = (l2 + abs(s)) * draw(st.floats(1.15, 3.0))
    mech = SliderCrank(
        crank_length=l2,
        coupler_length=l3,
        offset=s,
        crank_mass=draw(st.floats(0.02, 1.0)),
        coupler_mass=draw(st.floats(0.02, 1.0)),
        slider_mass=draw(st.floats(0.02, 1.0)),
    )
    cw = Counterweight(draw(st.floats(0.0, 0.3)), draw(st.floats(-0.2, 0.2)), draw(st.floats(-0.1, 0.1)))
    sc = preset("paper")
    return Scenario(mechanism=mech, counterweight=cw, joint=sc.joint).with_omega(
        draw(st.floats(10.0, 1000.0))
    )
