"""The paper's published numbers (Tables 1-3, Sec. 5.1-5.3) that the report sets beside
ours, and our caption of each of its figures that the report draws."""

# The paper's figures (Tables 1-3, Sec. 5.1-5.3)
PAPER_CPU = {"idvd": (3, 4, 7, 7), "lglps7": (4, 16, 94, 281), "lglps10": (7, 39, 330, 1016)}  # Table 1
PAPER_NODES = (15, 25, 50, 75)
PAPER_OPEN_LOOP = {15: (1.60, 3.80), 25: (0.90, 0.88), 50: (0.86, 0.16), 75: (0.38, 0.41)}  # Table 2
PAPER_SITL = {"idvd": (0.1, 1.1), "lglps7": (0.2, 8.2), "lglps10": (0.7, 0.5)}  # Table 3
PAPER_J_GAP = 0.24  # Sec. 5.1: IDVD's J about 24% above the 10-state LGLPS
PAPER_ONLINE_J = (0.26, 0.68, 0.85)  # Sec. 5.3: J of the first plan and of the two updates
PAPER_TRIALS = 200  # per set, all 400 docked (Sec. 5.2)


CAPTIONS = {  # the paper's figure number -> our caption (the command that regenerates it is added)
    4: (
        "The 7-state solution: 3D path with the current, u and w, yaw and yaw rate (bound r_max dashed), the controls (bound "
        "dashed): they jump at both ends (Eqs. 11-12 are not enforced)."
    ),
    5: ("Co-states of the 7-state solution: lambda_x, lambda_y, lambda_z should be constant (Eq. 18); lambda_r near 0 on the singular arc (Eq. 23)."),
    6: "Hamiltonian (17) of the 7-state solution (constant if optimal; dashed: its median).",
    7: ("Bird's view: the 10-state against the 7-state solution and the IDVD initial guess of both; right: the arrival, funnel to scale."),
    8: (
        "The 10-state solution: u and w, yaw, yaw rate; the control states T_u, T_w, T_r with the bounds (14) and BCs (11)-(12) "
        "met; the new controls v = dT/dt with the bounds (25), bang-singular-bang (Eq. 28)."
    ),
    9: "Co-states of the 10-state solution, with lambda_Tu, lambda_Tw, lambda_Tr of Eq. (27).",
    10: "Hamiltonian (26) of the 10-state solution.",
    11: "The 3D paths from the start to the DS: IDVD and both LGLPS solutions; funnel to scale, depth exaggerated.",
    12: "Surge and heave speeds, yaw and yaw rate (bound dashed) of each method: all BCs met; IDVD aligns with the DS at arrival.",
    13: "Controls of each method with the bounds (14) dashed.",
    14: "Second derivatives of the coordinates by Eq. (9) at the nodes: IDVD departs and arrives smoothly (Eqs. 9-10).",
    15: "IDVD's speed factor lambda = dtau/dt over the virtual arc, its derivative, and the mapping t(tau) between the domains.",
    16: "J (Eq. 16, on each method's PCHIP controls at 2001 even times, so methods compare alike) against the number of nodes.",
    17: "Median CPU time of the solve (of the repeats Table 1 states) against the number of nodes, log scale.",
    18: ("Where the nodes fall in time: the LGL nodes of both LGLPS formulations (Eq. 32) and IDVD's (even in the virtual arc, Eq. 60)."),
    19: (
        "The IDVD plan, its controls integrated open loop, and the SITL run on the 6-DOF vehicle: 3D, the arrival to scale with "
        "Eq. (67)'s 0.6 m circle, and the SITL's distance from the plan."
    ),
    20: (
        "The plan's controls against the SITL vehicle's delivered surge force, heave force and yaw moment (its five thrusters). "
        "They differ where the 6-DOF vehicle is not the guidance model: in heave it also holds its 3.3 N net buoyancy "
        "(models/vehicles/remus100/remus100.toml) and meets REMUS-100's own damping and 66 kg heave inertia (the plan's model: 30.5 kg); "
        "the ripple is the controller's answer to the estimator noise."
    ),
    21: ("Box plots per set of the final position and heading errors (Eq. 67's tolerances dashed) and of the first plan's solve time."),
    23: (
        "One online realisation: each plan flown from its update point (circles) towards the DS its USBL fix showed (triangles), "
        "the SITL path, the true DS and the no-fly zones (dashed: the planner's margin)."
    ),
    24: "Surge and heave speed, yaw and yaw rate of every plan of the realisation.",
    25: "Controls of every plan of the realisation, with the bounds (14) dashed (this scenario caps T_w at 10 N).",
}
