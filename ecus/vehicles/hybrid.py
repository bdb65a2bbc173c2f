"""The results procedures every hybrid with a battery shares (docs/models.md §9), on top of ``charge``:
runs from a chosen starting SOC, charge-balanced CS tables, CD tables of a plug-in and the SAE J2841
utility-factor weighting, the J1711 figure.

A vehicle class derives from ``BatteryHybrid`` and supplies ``build_ecus`` (battery started at
``soc_start_for(cycle)``), ``metrics``, ``performance``, ``cs_soc_guess`` (first guess of the
charge-balanced start) and ``cd_floor`` (the SOC where charge depletion ends); ``CD_ON_COLUMN``
names the history column of an engine whose start ends the CD range (None: the SOC alone), and
``CD_FUEL_COLUMN`` its fuel accumulator.
"""

from __future__ import annotations

from ecus.fuel_bound import cs_fuel_bound, has_bound
from ecus.plant.fuels import ENERGIES, fuel, mpgge, tank_range_km
from ecus.vehicles import charge
from ecus.vehicles.metrics import combine, cycle_rows, cycle_table
from ecus.vehicles.params import VehicleParams

CS_KEYS = ("fuel_wh_per_km", "wtw_ghg_g_per_km", "net_tractive_wh_per_km", "net_battery_wh_per_km")
CD_KEYS = ("battery_dc_wh_per_km", "grid_ac_wh_per_km", "cd_range_km", "fuel_wh_per_km", "wtw_ghg_g_per_km")


class BatteryHybrid:
    CD_ON_COLUMN: str | None = "GCU.on"
    CD_FUEL_COLUMN = "GCU.fuel_j"

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self.name = params.name
        self.fuel = fuel(params.engine.fuel)
        self.soc_initial = params.battery.soc_max if params.battery.initial_soc is None else params.battery.initial_soc
        self.soc_start: float | None = None   # set by the procedures while they run
        self.balanced_soc: dict[str, float] = {}  # cycle → charge-balanced starting SOC (from a table)
        self.cs_runs: dict = {}   # the charge-balanced runs of the last table, by cycle
        self.cd_runs: dict = {}   # the CD sequences of the last table, by cycle

    def cs_soc_guess(self) -> float:
        raise NotImplementedError

    def cd_floor(self) -> float:
        raise NotImplementedError

    def performance(self, bench) -> dict:
        raise NotImplementedError

    def soc_start_for(self, cycle) -> float:
        """A procedure's starting SOC, else the charge-balanced one of a cycle a table found, else the file's."""
        if self.soc_start is not None:
            return self.soc_start
        return self.balanced_soc.get(cycle.name, self.soc_initial)

    # --- running from a chosen SOC ------------------------------------------------------------

    def _run_from(self, bench, cycle, soc_start: float):
        self.soc_start = soc_start
        try:
            return bench.run(cycle)  # a Cycle object: the bench does not keep it under the name
        finally:
            self.soc_start = None

    def _runner(self, bench, cycle_name: str):
        cycle = bench.cycle(cycle_name)
        return lambda soc_start: self._run_from(bench, cycle, soc_start)

    def charge_balanced_run(self, bench, cycle_name: str):
        """The CS run of a cycle, charge balanced; its metrics carry the iteration count. The start is
        sought in the battery's window, from ``cs_soc_guess``."""
        b = self.params.battery
        result, iterations = charge.charge_balanced(self._runner(bench, cycle_name), b.soc_min, b.soc_max,
                                                    self.cs_soc_guess())
        result.metrics["charge_balance_iterations"] = iterations
        self.balanced_soc[result.cycle] = result.metrics["soc_start"]
        return result

    def charge_depleting_runs(self, bench, cycle_name: str, extra_repeats: int = 0) -> charge.DepletingRuns:
        b = self.params.battery
        return charge.charge_depleting(self._runner(bench, cycle_name), b.soc_max, self.cd_floor(),
                                       extra_repeats=extra_repeats, on_column=self.CD_ON_COLUMN,
                                       fuel_column=self.CD_FUEL_COLUMN)

    # --- tables -------------------------------------------------------------------------------

    def _cs_table(self, bench) -> dict:
        self.cs_runs = cycle_rows(lambda name: self.charge_balanced_run(bench, name))
        rows = {name: r.metrics for name, r in self.cs_runs.items()}
        combined = combine(rows, CS_KEYS)
        f = combined["fuel_wh_per_km"]
        combined.update({"mpgge": mpgge(f), "range_km": tank_range_km(f, self.fuel),
                         "road_load_powertrain_eff_pct": 100.0 * combined["net_tractive_wh_per_km"] / f})
        return cycle_table(rows, combined)

    def _cd_table(self, bench) -> dict:
        grid, own = ENERGIES["grid"].wtw_ghg_g_per_kwh, self.fuel.wtw_ghg_g_per_kwh
        self.cd_runs = cycle_rows(lambda name: self.charge_depleting_runs(bench, name))
        rows = {name: runs.metrics(self.params.charger_eff, grid, own) for name, runs in self.cd_runs.items()}
        return cycle_table(rows, combine(rows, CD_KEYS))

    def fuel_bound(self, bench) -> dict:
        """The least CS fuel of the car's components on each cycle (``ecus.fuel_bound``), and combined;
        on a cycle with a charge-balanced run (``cs_runs``) at that run's SOC change, so that the bound
        and the run carry the same net battery energy (up to 1 % of the fuel energy, about 3 % of fuel)."""
        def bound(name: str) -> dict:
            run = self.cs_runs.get(name)
            change = run.metrics["soc_end"] - run.metrics["soc_start"] if run is not None else 0.0
            return cs_fuel_bound(self.params, bench.cycle(name), soc_change=change)
        rows = cycle_rows(bound)
        return cycle_table(rows, combine(rows, ("fuel_wh_per_km", "engine_shaft_wh_per_km")))

    def table(self, bench) -> dict:
        """CS (and for a plug-in CD and UF-weighted) results, performance, and where it covers the car
        the least CS fuel of its components (``fuel_bound``, after the CS runs: at their SOC change)."""
        cs = self._cs_table(bench)
        bound = {"fuel_bound": self.fuel_bound(bench)} if has_bound(self.params) else {}
        if not self.params.plug_in:
            return {**cs, "performance": self.performance(bench), **bound}
        cd = self._cd_table(bench)
        cs_c, cd_c = cs["combined"], cd["combined"]
        uf = charge.utility_factor(cd_c["cd_range_km"])
        fuel_w = (1.0 - uf) * cs_c["fuel_wh_per_km"] + uf * cd_c["fuel_wh_per_km"]
        grid_w = uf * cd_c["grid_ac_wh_per_km"]
        weighted = {"utility_factor": uf, "fuel_wh_per_km": fuel_w, "grid_ac_wh_per_km": grid_w,
                    "total_wh_per_km": fuel_w + grid_w,
                    "wtw_ghg_g_per_km": (1.0 - uf) * cs_c["wtw_ghg_g_per_km"] + uf * cd_c["wtw_ghg_g_per_km"]}
        return {"cs": cs, "cd": cd, "uf_weighted": weighted, "performance": self.performance(bench), **bound}

    def plot_j1711(self, bench, out_path, cycle_name: str = "udds") -> charge.DepletingRuns:
        """J1711-style figure of a CD + CS sequence (fuel and electricity per repeat, SOC)."""
        from ecus.plots import plot_j1711
        runs = self.charge_depleting_runs(bench, cycle_name, extra_repeats=1)
        plot_j1711(self.params, cycle_name, runs, out_path)
        return runs
