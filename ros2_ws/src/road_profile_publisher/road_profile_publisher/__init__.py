from .profiles import Bump, Iso8608, RoadInput, SineSweep, Tabulated, iso8608_psd, load_csv  # noqa: F401
