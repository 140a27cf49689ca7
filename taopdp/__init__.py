"""taopdp: UAV routing for traffic monitoring (TAOP-DP, OTOP-RV and variants)."""

__version__ = "0.1.0"
