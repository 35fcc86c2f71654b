from . import (
    ch4_examples,
    eval_sensitivity,
    pictures,
    real_experiments,
    report,
    segment_real,
    segment_scores,
    table_3_1,
    table_3_3,
    table_3_4,
    table_6_5,
)
