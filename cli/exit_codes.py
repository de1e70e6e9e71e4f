"""Exit codes of ``tamp solve``, shared by the command line and ``tamp compare``."""

SOLVED = 0
INTERNAL_ERROR = 1
INPUT_ERROR = 2  # also: the plan was found but could not be written (it is printed on stdout anyway)
UNSOLVABLE = 3
TIME_LIMIT = 4
OUT_OF_MEMORY = 5  # a MemoryError, e.g. beyond --memory-limit: "out of memory (limit N MB)"

EXIT_CODES_HELP = (
    "Exit codes: 0 plan found; 1 internal error (a bug: please report it with --debug output); "
    "2 input error (bad PDDL, options, attachments or scene, or an output file that cannot be written: "
    "the plan is then printed anyway); "
    "3 no plan exists (the reachable search space was exhausted); 4 time limit reached; "
    "5 out of memory (see --memory-limit)."
)

BY_STATUS = {"solved": SOLVED, "unsolvable": UNSOLVABLE, "timeout": TIME_LIMIT}
