"""``lfdc bench``: the paper's tables (``paper``) and the speed figures (``perf``), rerun.

``tables`` holds what the paper reports, ``provenance`` what every results file records,
``baseline_fair`` the naive-SAC configuration given a fair budget, ``paper`` the run,
``report`` its Markdown and chart, ``compare`` the regression check against committed
results, ``perf`` the speed measurements.
"""
