"""`auvdock reproduce`: the paper's evaluation end to end, every table beside the paper's.

    auvdock reproduce [--out DIR] [--quick] [--workers N] [--seed S] [--figure N]

writes DIR/report.md, the figures as PNG beside it (each captioned with the paper's figure
number and the command that regenerates it alone) and DIR/report.json (every table's
cells). Sections: Sec. 3.3 (the LGLPS benchmark, Figs. 4-10), Sec. 4/5.1 (IDVD beside
both LGLPS solutions, Figs. 11-15), Table 1 and Figs. 16-18 (`auvdock compare`), Table 2
(open-loop propagation, guidance/propagate.py), Table 3 and Figs. 19-20 (the closed-loop
SITL run), Fig. 21 (the Monte Carlo campaign, both sets, 10% hydrodynamics) and
Figs. 23-25 (one online realisation and the online campaign's success rate).

Sizes: the full run (the paper's 200 + 200 trials), `--quick` (one solve per Table 1
cell, a few trials; the same figures) and a test-only `--tiny` (two node counts, 25-node
references, one trial per set: a check that the pipeline works, not a reproduction; the
report says so).
Numbers are deterministic for a seed; timings are not. The report's files are written to
a staging folder first and moved into DIR at the end, so a failure leaves them as they
were; the campaigns run through the campaign API (`auvdock.campaign.run_campaign`, what
`auvdock montecarlo` runs), each in its folder DIR/montecarlo-offline/ and
DIR/montecarlo-online/, written as its trials finish. A folder that holds the same campaign
(an earlier run of the same command, finished or interrupted) is resumed: its finished
trials are kept (the report says how many) and only the rest run; one that holds anything
else of a campaign's (another seed or size) is refused before any work: this command
never removes or replaces what it did not make.

The solve times are the planners' `cpu_time_s` (time.process_time of the solve alone, set-up
apart), as the paper's Table 1 is CPU time. Decision: that table prints no unit; we
read it as milliseconds (its Requirement 7: a fraction of a second) and compare ratios.

The package, by responsibility: `command` (the options checked, the report assembled in a
staging folder and published, its header and provenance), `evaluation` (the evaluation's
data, each piece computed once: the solutions, Table 1's rows, the SITL runs, the
campaigns on one Dask cluster, the online realisation), `sections` (each section and table
beside the paper's), `writer` (the report's markdown, tables and figures) and `paper` (the
paper's published numbers and our captions of its figures).
"""

from .command import cmd_reproduce

__all__ = ["cmd_reproduce"]
