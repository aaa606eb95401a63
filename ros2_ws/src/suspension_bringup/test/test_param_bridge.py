"""The view's parameter values: ROS's typed values to the client's and back, refused when the type differs."""
import pytest
from rcl_interfaces.msg import ParameterType as T
from rcl_interfaces.msg import ParameterValue
from suspension_bringup.param_bridge import to_native, to_ros


@pytest.mark.parametrize('like,value,field,expected', [
    (T.PARAMETER_DOUBLE, 2, 'double_value', 2.0),                 # a JSON integer is a double's value
    (T.PARAMETER_DOUBLE, 0.1, 'double_value', 0.1),
    (T.PARAMETER_INTEGER, 3.0, 'integer_value', 3),
    (T.PARAMETER_BOOL, False, 'bool_value', False),
    (T.PARAMETER_STRING, 'skyhook', 'string_value', 'skyhook'),
    (T.PARAMETER_DOUBLE_ARRAY, [1, 2.5], 'double_array_value', [1.0, 2.5]),
    (T.PARAMETER_STRING_ARRAY, ['a', 'b'], 'string_array_value', ['a', 'b']),
])
def test_values_of_the_declared_type_go_through_and_come_back(like, value, field, expected):
    v = to_ros(value, like)
    got = getattr(v, field)
    assert (list(got) if isinstance(expected, list) else got) == expected and v.type == like
    assert to_native(v) == expected and type(to_native(v)) is type(expected)


@pytest.mark.parametrize('like,value', [
    (T.PARAMETER_DOUBLE, 'high'), (T.PARAMETER_DOUBLE, True), (T.PARAMETER_INTEGER, 2.5),
    (T.PARAMETER_BOOL, 1), (T.PARAMETER_STRING, 3), (T.PARAMETER_DOUBLE_ARRAY, 1.0),
    (T.PARAMETER_DOUBLE_ARRAY, [1.0, 'x']), (T.PARAMETER_BYTE_ARRAY, [1, 2]),
])
def test_values_of_another_type_are_refused_before_the_node(like, value):
    with pytest.raises(ValueError):
        to_ros(value, like)


def test_unset_and_byte_array_values_are_not_offered():
    assert to_native(ParameterValue(type=T.PARAMETER_NOT_SET)) is None
    assert to_native(ParameterValue(type=T.PARAMETER_BYTE_ARRAY)) is None
