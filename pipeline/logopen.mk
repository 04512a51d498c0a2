# logopen (Makefile.runs, pipeline/rev/rev.mk): a recipe's shell opens fd 3 on the stage's log,
# `$(logopen); tool ... >&3 2>&1`. A run whose <target>.checkpoint is there (it resumes, where
# the stage's options say --resume) appends to the log after a marker line, so that the log of
# the run before is kept; the tool's own line says from which step it resumes. The marker does
# not start with "==>", which announces a stage (pipeline/progress.py), and
# pipeline/rev/rev_table.py reads what follows the last one.
logopen = if [ -e $@.checkpoint ] && [ -e $@.log ]; then \
  echo "--- $@.checkpoint present: the log goes on, $$(date -u +%FT%TZ)" >> $@.log; exec 3>>$@.log; \
  else exec 3>$@.log; fi
