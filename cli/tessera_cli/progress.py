"""How `tessera watch` shows a job: on a terminal one progress bar redrawn
in place (spp, error estimate, ETA); otherwise one plain line per pass."""
import shutil


def eta_seconds(samples_done, spp, elapsed):
    """Seconds left at the rate so far (samples per pixel per second)."""
    if samples_done <= 0 or elapsed <= 0:
        return None
    return max(0.0, (spp - samples_done) * elapsed / samples_done)


def duration(seconds):
    if seconds is None:
        return "?"
    seconds = int(round(seconds))
    if seconds < 60:
        return "%d s" % seconds
    if seconds < 3600:
        return "%d min %02d s" % divmod(seconds, 60)
    return "%d h %02d min" % (seconds // 3600, seconds % 3600 // 60)


def figures(p, pixels):
    """The numbers of one progress event, as words."""
    done, spp, elapsed = p["samples_per_pixel"], p["spp"], p["elapsed_s"]
    parts = ["%d/%d spp" % (done, spp)]
    if p.get("error_estimate"):
        text = "error %.2e" % p["error_estimate"]
        if p.get("target_error"):
            text += " (target %.2e)" % p["target_error"]
        parts.append(text)
    mean = p.get("samples_mean", done)
    if pixels and elapsed > 0:
        parts.append("%.2f Msamples/s" % (pixels * mean / elapsed / 1e6))
    parts.append("%.1f s" % elapsed)
    # The server's ETA knows where a target-error job's tiles will stop.
    eta = p["eta_s"] if "eta_s" in p else eta_seconds(done, spp, elapsed)
    parts.append("ETA " + duration(eta))
    return parts


class Display:
    def __init__(self, out, tty, pixels=0):
        self.out, self.tty, self.pixels = out, tty, pixels
        self.drawn = False

    def progress(self, p):
        parts = figures(p, self.pixels)
        if not self.tty:
            self.out.write("progress: pass %d/%d, %s\n" % (p["pass"], p["passes"], ", ".join(parts)))
            self.out.flush()
            return
        width = shutil.get_terminal_size((80, 24)).columns
        text = "  ".join(parts)
        bar_width = max(10, min(40, width - len(text) - 10))
        fraction = p["samples_per_pixel"] / max(1, p["spp"])
        filled = int(round(bar_width * fraction))
        line = "[%s%s] %3d%%  %s" % ("#" * filled, "-" * (bar_width - filled), int(fraction * 100), text)
        self.out.write("\r" + line[:width - 1].ljust(width - 1))
        self.out.flush()
        self.drawn = True

    def end(self, event, data):
        if self.drawn:
            self.out.write("\n")
        text = "%s after %.1f s, %d spp" % (event, data.get("elapsed_s") or 0.0, data.get("samples_per_pixel") or 0)
        reasons = {"target_error": "reached the target error", "time_limit": "reached the time limit"}
        if data.get("stop_reason") in reasons:
            text += " (%s, %.1f spp on average)" % (reasons[data["stop_reason"]], data.get("samples_mean") or 0.0)
        if data.get("error"):
            text += ": " + data["error"]
        self.out.write(text + "\n")
        self.out.flush()
