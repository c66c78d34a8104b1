"""Initial-trajectory generators (seeders), one module each, behind ``seeders.base.Seeder``."""
