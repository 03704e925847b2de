"""The three outcome rates (eval.outcomes): a wrong action is never counted as not understood."""

from dcg.kinds import Kind
from dcg.symbols import parse_symbol as s
from eval.outcomes import Outcome, OutcomeRecord, outcome_of, rates


def test_outcomes_keep_wrong_actions_apart():
    nav = s("action(navigate,jem)")
    assert outcome_of(nav, True, (nav,), Kind.ACTION) == Outcome.RIGHT
    assert outcome_of(nav, True, (), Kind.UNKNOWN) == Outcome.NOT_UNDERSTOOD
    assert outcome_of(nav, True, (s("action(navigate,harmony)"),), Kind.ACTION) == Outcome.ACTED_WRONGLY
    where = s("ask_where(drill)")
    assert outcome_of(where, False, (s("action(pickup,drill)"),), Kind.ACTION) == Outcome.ACTED_WRONGLY
    assert outcome_of(where, False, (where,), Kind.QUESTION) == Outcome.ANSWERED_RIGHT
    assert outcome_of(None, False, (), Kind.UNKNOWN) == Outcome.ANSWERED_RIGHT
    recs = [OutcomeRecord(str(i), "", nav, True, p, k, outcome_of(nav, True, p, k), 1.0)
            for i, (p, k) in enumerate([((nav,), Kind.ACTION), ((), Kind.UNKNOWN)])]
    r = rates(recs)
    assert r["in_scope_right"]["k"] == 1 and r["in_scope_not_understood"]["k"] == 1
    assert r["acted_wrongly"]["k"] == 0 and r["n"] == 2
