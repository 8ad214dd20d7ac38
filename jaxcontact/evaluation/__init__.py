"""The evaluation stage: the paper's own numbers (:mod:`.paper`) and the tables that set ours beside them,
rebuilt from the committed result files (:mod:`.reproduce`). Imports nothing heavier than numpy."""
