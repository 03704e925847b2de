import pytest
from hypothesis import given, strategies as st

from dcg.errors import SymbolSyntaxError
from dcg.symbols import Symbol, parse_symbol, parse_symbols, split_symbol_texts


@pytest.mark.parametrize("text", [
    "object(jem)", "object_type(drill)", "spatial_relation(left)", "region(left,laptop)",
    "connected(columbus,harmony)", "located(drill,jem)", "action(navigate,columbus)",
    "action(pickup,drill)",
    "constraint(constraint_type=inside,payload=o0,reference=o1,reference_relation=na)",
    'container(container_type=row,object_ids="chair0,chair1")',
    "region_container(container(container_type=row,object_ids=c0),spatial_relation_type=center)",
    "number(value=2)", 'object_color(object_color_type="light blue")', "empty()",
])
def test_canonical_text_round_trips(text):
    sym = parse_symbol(text)
    assert sym.text == text
    assert parse_symbol(sym.text) == sym
    assert hash(parse_symbol(text)) == hash(sym)


def test_connected_is_canonical_whichever_order():
    assert parse_symbol("connected(harmony,columbus)") == parse_symbol("connected(columbus,harmony)")
    assert str(Symbol.make("connected", "jem", "harmony")) == "connected(harmony,jem)"


def test_attributes_are_sorted_and_kinds():
    a = parse_symbol("constraint(payload=o0,constraint_type=inside)")
    assert a.text == "constraint(constraint_type=inside,payload=o0)"
    assert a.kind == "concept"
    assert parse_symbol("connected(a,b)").is_declarative
    assert parse_symbol("located(a,b)").is_declarative
    assert parse_symbol("action(navigate,jem)").is_action
    assert parse_symbol("region(left,laptop)").get("object") == "laptop"


def test_symbols_order_and_dedupe():
    syms = parse_symbols(["region(left,b)", "object(b)", "object(a)", "object(b)"])
    assert [s.text for s in syms] == ["object(a)", "object(b)", "region(left,b)"]
    assert sorted(syms, reverse=True)[0].text == "region(left,b)"


@pytest.mark.parametrize("bad", [
    "object(", "object(jem", "object jem", "(jem)", "object(jem))", "region(left)",
    "action(navigate,jem,extra)", "x(a=1,b)", "x(a=1,a=2)", "object(jem)trailing", "Object-x(a)",
])
def test_malformed_symbols_raise_clear_errors(bad):
    with pytest.raises(SymbolSyntaxError):
        parse_symbol(bad)


def test_split_grounding_set_respects_nesting_and_quotes():
    text = 'object(a)  region_container(container(object_ids="x y"),t=1) region(left,b)'
    assert split_symbol_texts(text) == [
        "object(a)", 'region_container(container(object_ids="x y"),t=1)', "region(left,b)"]


_value = st.text(alphabet=st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=8)


@given(name=st.from_regex(r"[a-z][a-z_]{0,6}", fullmatch=True),
       args=st.lists(_value, max_size=3),
       attrs=st.dictionaries(st.from_regex(r"[a-z][a-z0-9_]{0,5}", fullmatch=True), _value, max_size=3))
def test_any_generic_symbol_round_trips(name, args, attrs):
    from dcg.symbols import SYMBOL_CLASSES

    if name in SYMBOL_CLASSES:
        return
    sym = Symbol.make(name, *args, **attrs)
    assert parse_symbol(sym.text) == sym
