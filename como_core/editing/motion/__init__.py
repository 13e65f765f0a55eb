"""Motion synthesis for edits: the decoded draft spliced into the source, refinement towards
codes and joint-space goals, and the physics (feet, floor, root speed)."""
