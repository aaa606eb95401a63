"""The pythonfmu slaves of the exported FMUs (``suspension_bringup.fmu_export`` builds them): scripts, each
packed into its FMU with ``fmi_base`` and the project's pure packages; not imported by the stack."""
