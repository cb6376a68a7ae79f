"""The verdict of every paper claim is pinned (section 3.2 and Figs. 17-19 of ../shared/paper/).

A changed verdict fails here: explain it in the commit that changes the pin. The numbers
behind each verdict are in buscosim paper-claims; the contradicted ones are discussed in
docs/model-notes.md and come from the corrected eq. 13 (total mass m in row 1).
"""

from cosim.studies.claims import evaluate_claims, format_claims

PINNED = [  # (start of the claim's text, holds)
    ('Increasing V0 is always destabilizing (stability, once lost ', False),
    ('Reducing C3 destabilizes (empty, low damping)', True),
    ('At high C3 a reduction of C1 destabilizes (empty, low dampin', True),
    ('At high C3 a reduction of C1 destabilizes (empty, high dampi', False),
    ('At high C3 an increase of C2 destabilizes (empty, low dampin', True),
    ('At high C3 an increase of C2 destabilizes (empty, high dampi', False),
    ('At high C3, c in the low range (0-1e4) is scarcely influenti', False),
    ('Increasing c saturates (empty, C3 = 152): the gain from 8e4 ', True),
    ('High c enhances the sensitivity of the threshold to C3 (empt', True),
    ('The worst mass distribution is front empty + trailer full (h', True),
    ('Increasing b_R is strongly stabilizing for the Hopf threshol', True),
    ('Increasing b_R is strongly stabilizing for the Hopf threshol', True),
    ('b_R > 0 brings a divergence threshold whose speed falls as b', True),
    ('Increasing l_R (b_R = 0) is stabilizing but scarcely influen', False),
    ('Scaling all masses and inertias alike has minor effects (ful', False),
    ('Increasing the trailer mass destabilizes (Fig. 14a)', True),
    ('Increasing the front mass stabilizes (Fig. 14b)', True),
    ('k = 0 gives only Hopf thresholds; k > 0 adds divergence bran', True),
    ('High k broadens the instability in the lower part of the map', True),
    ('Damping cannot prevent divergence (a0 does not depend on c);', True),
    ('Fig. 17: empty, 40 km/h, c = k = 0 (paper: oscillating insta', True),
    ('Fig. 18: full, 50 km/h, c = k = 0 (paper: divergence instabi', False),
    ('Fig. 19: front empty + trailer full, 80 km/h, c = 0, k = 150', True),
]


def test_every_claim_keeps_its_verdict():
    claims = evaluate_claims()
    assert len(claims) == len(PINNED)
    for claim, (start, holds) in zip(claims, PINNED):
        assert claim.text.startswith(start), (claim.text, start)
        assert claim.holds is holds, f"verdict changed: {claim.text} ({claim.numbers})"


def test_report_counts_match_the_verdicts():
    text = format_claims(evaluate_claims())
    n_yes = sum(h for _, h in PINNED)
    assert f"{n_yes} of {len(PINNED)} claims supported" in text
    assert text.count("[CONTRADICTED]") == len(PINNED) - n_yes
