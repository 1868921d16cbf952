# Paper: each paper's own controller model error, i.e. the task's model_error of
# configs/tasks/<task>.yaml: WallPolish +25 % (m1, m2, I1, I2), FineMotion -10 %
# (m1, m2, I1, I2), CircleConstraint +25 % (m1, m2; the paper's controller needs
# no model), FreeMotion +25 % (all but lengths, for model-based comparisons),
# PayloadTracking the paper's estimated load (m2 -36.7 %, lc2 -10.5 %, I2 -5.5 %).
# Behaves exactly as nominal; the rows are labelled "paper" and record the errors.
description: each paper's own model-error level (the task's model_error)
scenarios:
  paper:
    model_error: {base: task}
