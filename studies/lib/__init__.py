"""What the runnable studies share (never a study itself): the command line and study folders
(``common``), the robot trial as an optimizer's trial (``trials``), running an optimizer
(``learning``), the paper's fixed-point evaluations (``paper_runs``), the perturbation re-runs
(``robustness``) and the figures (``figures``)."""
