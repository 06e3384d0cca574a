"""GET-Zero's published numbers, for the reader's comparison only (nothing here is measured)."""

from __future__ import annotations

from lerobot_get.hands import SPLITS

# GET-Zero Table 1 (deg/s, mean over 5 seeds), for the reader's comparison only.
PAPER = {"RL experts": {"train": 16.50},
         **{row: dict(zip(SPLITS, scores)) for row, scores in {
             "ET": (14.82, 8.68, 12.92, 8.12), "ET+DFS": (15.03, 6.45, 14.37, 6.27),
             "ET+SL": (14.68, 8.19, 12.71, 7.60), "ET+PE+SE": (16.03, 9.65, 15.30, 9.05),
             "ET+PE+SL": (16.10, 9.56, 15.59, 8.81), "ET+SE+SL": (16.24, 10.04, 15.74, 9.75),
             "GET": (16.32, 10.07, 15.80, 9.75)}.items()}}
# Fig. 5's nested training sets: GET-Zero's shuffled order (DatasetSize*.yaml) where it names our train
# hands, the rest by id; one hand is 001, as in GET-Zero's DatasetSize1.
PAPER_SIZE_ORDER = ("127", "009", "121", "023", "131", "154", "002", "169", "103", "123")
