"""The paper's optimiser and what stands around it: the linear quadrotor + gimbal model (`model`), one
sparse QP per shot (`qp`), its solvers, OSQP then PIQP (`solver`), keep-out rounds (`keepout`), the
planner that ties them with its checks (`planner`, `reach`, `plannable`, `budget`), the trajectory and
its figures (`trajectory`, `metrics`), global time optimisation and the nearest feasible timing
(`timing`, `fit_timing`), and plan files with their verification (`planfile`, `plan_check`)."""
