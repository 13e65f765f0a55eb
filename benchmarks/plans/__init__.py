"""The plan benchmark (`como bench plans`): does the decoded motion realize the plan's codes?
(The edit benchmark judged on output joints is benchmarks/edits/.)"""
