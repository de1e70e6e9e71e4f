"""Exit codes of ``tamp solve``, shared by the command line and ``tamp compare``."""

SOLVED = 0
INTERNAL_ERROR = 1
INPUT_ERROR = 2
UNSOLVABLE = 3
TIME_LIMIT = 4

EXIT_CODES_HELP = (
    "Exit codes: 0 plan found; 1 internal error (a bug: please report it with --debug output); "
    "2 input error (bad PDDL, options, attachments or scene); "
    "3 no plan exists (the reachable search space was exhausted); 4 time limit reached."
)

BY_STATUS = {"solved": SOLVED, "unsolvable": UNSOLVABLE, "timeout": TIME_LIMIT}
