"""``python -m viability.lab.campaign``: the long campaign (:mod:`~viability.lab.campaign`)."""

from viability.lab.campaign.runs import main

if __name__ == "__main__":  # pragma: no cover - the long campaign, run by hand
    raise SystemExit(main())
