"""OR-Tools CP-SAT without its linearization proves a non-optimal objective (9.15.6755).

Run: python docs/upstream/cpsat_false_optimum_lin0_repro.py
The model (5 tasks, 2 agents, optional intervals, no-overlap, one circuit, an abs
equality; objective 6 * makespan + secondary terms) is the text proto next to this file.
With `linearization_level: 0` CP-SAT returns OPTIMAL 13500 (with or without presolve);
with the default linearization it returns OPTIMAL 12000, a smaller objective of the same
model.
"""

from pathlib import Path

from ortools.sat.python import cp_model

MODEL = Path(__file__).with_name("cpsat_false_optimum_lin0_model.pbtxt")


def solve(**params: int) -> None:
    model = cp_model.CpModel()
    model.proto.parse_text_format(MODEL.read_text())
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    for name, value in params.items():
        setattr(solver.parameters, name, value)
    status = solver.solve(model)
    print(f"{params}: {solver.status_name(status)} objective={solver.objective_value:.0f}")


solve(linearization_level=0)  # OPTIMAL 13500 (wrong)
solve(linearization_level=0, cp_model_presolve=False)  # OPTIMAL 13500 (wrong)
solve()  # OPTIMAL 12000
