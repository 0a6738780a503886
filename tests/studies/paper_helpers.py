"""What the tests of the two paper studies (studies.nao, studies.slopes) share."""

# the keys of every paper study's summary.json (the last six from studies.lib.paper_runs.finish)
SUMMARY_KEYS = {"study", "settings", "seeds", "box"} | {
    "table",
    "paper",
    "figures",
    "wall_s",
    "departures",
    "agree_rule",
}
SEEDS = (0, 1)  # --quick runs the first two of the default seeds 0-4
