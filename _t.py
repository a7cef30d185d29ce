from clearance_env.robust.config import load_study, parse_study
s = load_study("examples/four_bar_two_joints.toml")
print(s.scenario.clearance_joints, s.envelope.fixed, s.verification_model)
txt = open("examples/four_bar_two_joints.toml").read() + "\n[clearance.B]\nradius = 1e-7\nstiffness = 1e11\n"
txt = txt.replace("[[counterweight]]", "[clearance.B]\nradius = 1e-7\nstiffness = 1e11\n\n[[counterweight]]",1).rsplit("\n[clearance.B]",1)[0]
s2 = parse_study(txt)
print(s2.scenario.clearance_joints, s2.envelope.fixed)
from clearance_env.robust.envelope import envelope_points
for p in envelope_points(s2.envelope)[:2]:
    print([ (j.name, j.clearance, j.contact.stiffness) for j in s2.envelope.scenario_at(s2.scenario, p).clearance_joints])
for bad in ['[clearance.B]\nfoo = 1\n', '[clearance.O4]\nradius = 1e-5\n', '[clearance.B]\nradius = [1e-5, 2e-5]\n']:
    try: parse_study(txt.replace("[clearance.B]\nradius = 1e-7\nstiffness = 1e11\n", bad))
    except ValueError as e: print(e)
try: parse_study(txt.replace('joints = ["A", "B"]', 'joints = ["A", "B"]\njoint = "A"'))
except ValueError as e: print(e)
try: parse_study(txt.replace('joints = ["A", "B"]', 'joints = ["A", "C"]'))
except ValueError as e: print(e)
