// SngPlanPlugin: an lcm-spy plugin that draws the planner's trajectory_t, sng_t, route_t and
// traffic_light_list_t in a 2-D view, so that a developer sees the plan live.
//
// lcm-spy finds plugins on the CLASSPATH (lcm.util.ClassDiscoverer: every class that implements
// lcm.spy.SpyPlugin and has a no-argument constructor) and offers them for the channels whose
// fingerprint they accept: double-click such a channel, or right-click it and choose "SNG 2-D
// view". scripts/lcm-spy puts build/java/sng_spy_plugin.jar on the CLASSPATH (make spy).
//
// Each view draws the latest message of its channel (ChannelData.last, which lcm-spy keeps) and
// the latest of the other types seen by any open view, so opening TRAJECTORY, SNG, ROUTE and
// TRAFFIC_LIGHTS shows the plan over the navigation path, the route and the stop lines:
//   - ego frame (x forward = up, y left = left) once a trajectory_t is known: the route and the
//     stop lines moved into the frame of the plan's origin, the navigation path of sng_t (ego
//     frame), the plan;
//   - world frame (x east = right, y north = up) with a route_t or traffic_light_list_t only: the
//     route and its maneuvers, the stop lines.
// A traffic light is drawn as its stop line: a thick segment `width` long across the direction
// `yaw`, centred at (x, y); a light with a non-finite field or width <= 0 is left out.
// Colours: route blue, navigation path cyan (masked points hollow), plan yellow when OK, orange
// for fallback braking, red when not valid; the ego box green; stop lines pure red / yellow /
// green by the light's state, grey when unknown. Text: status, reason, TBT sentence, route, and
// "lights: N (red R, yellow Y, green G)" over the lights drawn.
import java.awt.BasicStroke;
import java.awt.Color;
import java.awt.Font;
import java.awt.Graphics;
import java.awt.Graphics2D;
import java.awt.RenderingHints;
import java.awt.event.ActionEvent;
import java.awt.geom.AffineTransform;
import java.awt.geom.Line2D;
import java.awt.geom.Path2D;
import java.awt.geom.Point2D;
import java.awt.geom.Rectangle2D;
import java.util.ArrayList;
import java.util.List;
import java.util.concurrent.atomic.AtomicInteger;

import javax.swing.AbstractAction;
import javax.swing.Action;
import javax.swing.JDesktopPane;
import javax.swing.JInternalFrame;
import javax.swing.JPanel;
import javax.swing.Timer;

import lcm.spy.ChannelData;
import lcm.spy.SpyPlugin;

public class SngPlanPlugin implements SpyPlugin {
  public static final String NAME = "SNG 2-D view";
  // lcm-spy's launcher puts $CLASSPATH on the JVM's class path and leaves it in the environment,
  // and its ClassDiscoverer scans both: every plugin is constructed twice. The first instance
  // serves, the others decline, so the menu lists the view once.
  private static final AtomicInteger INSTANCES = new AtomicInteger();
  private final boolean primary = INSTANCES.getAndIncrement() == 0;

  @Override
  public boolean canHandle(long fingerprint) {
    return primary && (fingerprint == sng.trajectory_t.LCM_FINGERPRINT
        || fingerprint == sng.sng_t.LCM_FINGERPRINT
        || fingerprint == sng.route_t.LCM_FINGERPRINT
        || fingerprint == sng.traffic_light_list_t.LCM_FINGERPRINT);
  }

  @Override
  public Action getAction(JDesktopPane jdp, ChannelData cd) {
    return new AbstractAction(NAME) {
      private static final long serialVersionUID = 1L;

      @Override
      public void actionPerformed(ActionEvent e) {
        View view = new View(cd);
        JInternalFrame frame =
            new JInternalFrame(NAME + ": " + (cd == null ? "?" : cd.name), true, true, true, true);
        frame.setContentPane(view);
        frame.setSize(500, 500);
        frame.setVisible(true);
        if (jdp != null) {
          jdp.add(frame);
          try {
            frame.setMaximum(true);
          } catch (java.beans.PropertyVetoException ex) {
            // keep the default size
          }
        }
        view.start();
      }
    };
  }

  @Override
  public String toString() {
    return "SngPlanPlugin (" + NAME + " of sng.trajectory_t, sng.sng_t, sng.route_t, sng.traffic_light_list_t"
        + (primary ? ")" : "; a second copy on the CLASSPATH, inactive)");
  }

  // The latest message of each type seen by any view (shared, so views combine).
  public static final class Scene {
    public volatile sng.trajectory_t trajectory;
    public volatile sng.sng_t sng;
    public volatile sng.route_t route;
    public volatile sng.traffic_light_list_t lights;

    public void offer(Object o) {
      if (o instanceof sng.trajectory_t) trajectory = (sng.trajectory_t) o;
      if (o instanceof sng.sng_t) sng = (sng.sng_t) o;
      if (o instanceof sng.route_t) route = (sng.route_t) o;
      if (o instanceof sng.traffic_light_list_t) lights = (sng.traffic_light_list_t) o;
    }
  }

  public static final Scene SHARED = new Scene();

  // A view of one channel: repaints at 10 Hz from ChannelData.last.
  public static final class View extends JPanel {
    private static final long serialVersionUID = 1L;
    private final transient ChannelData cd;
    private final transient Scene scene;
    private final Timer timer;

    public View(ChannelData cd) {
      this(cd, SHARED);
    }

    public View(ChannelData cd, Scene scene) {
      this.cd = cd;
      this.scene = scene;
      setBackground(new Color(30, 30, 34));
      timer = new Timer(100, e -> {
        if (this.cd != null && this.cd.last != null) this.scene.offer(this.cd.last);
        repaint();
      });
    }

    public void start() {
      timer.start();
    }

    @Override
    protected void paintComponent(Graphics g) {
      super.paintComponent(g);
      if (cd != null && cd.last != null) scene.offer(cd.last);
      draw((Graphics2D) g, getWidth(), getHeight(), scene);
    }
  }

  // ---- drawing (public for the headless check, cpp/tools/java/SpyPluginCheck.java)

  static final Color ROUTE = new Color(60, 140, 255);
  static final Color NAV = new Color(0, 220, 255);
  static final Color PLAN_OK = new Color(255, 220, 0);
  static final Color PLAN_FALLBACK = new Color(255, 140, 0);
  static final Color PLAN_INVALID = new Color(230, 40, 40);
  static final Color EGO = new Color(40, 200, 40);
  // stop lines by traffic_light_t.state; distinct from the colours above (the check counts them)
  static final Color LIGHT_RED = new Color(255, 0, 0);
  static final Color LIGHT_YELLOW = new Color(255, 255, 0);
  static final Color LIGHT_GREEN = new Color(0, 255, 0);
  static final Color LIGHT_UNKNOWN = new Color(150, 150, 150);
  static final String[] STATUS = {"UNKNOWN", "OK", "FALLBACK_BRAKE", "STALE_INPUT",
                                  "INVALID_INPUT", "NO_ROUTE", "OFF_ROUTE", "MODEL_ERROR"};

  static boolean finite(double v) {
    return !Double.isNaN(v) && !Double.isInfinite(v);
  }

  // A world point in the view frame: ego frame of the trajectory's origin, else the world.
  static Point2D.Double worldToView(double x, double y, sng.trajectory_t t) {
    if (t == null) return new Point2D.Double(x, y);
    double c = Math.cos(t.origin_yaw), s = Math.sin(t.origin_yaw);
    double dx = x - t.origin_x, dy = y - t.origin_y;
    return new Point2D.Double(c * dx + s * dy, -s * dx + c * dy);
  }

  // Points of the view frame: ego frame of the trajectory's origin, else the world.
  static List<Point2D.Double> routeInView(sng.route_t r, sng.trajectory_t t) {
    List<Point2D.Double> out = new ArrayList<>();
    if (r == null) return out;
    int n = Math.min(r.num_points, Math.min(r.x.length, r.y.length));
    for (int i = 0; i < n; i++) {
      Point2D.Double p = worldToView(r.x[i], r.y[i], t);
      if (finite(p.x) && finite(p.y)) out.add(p);
    }
    return out;
  }

  // The lights of a list that are drawn: the first min(num_lights, lights.length), not null,
  // with finite x, y, yaw, width and width > 0.
  static List<sng.traffic_light_t> drawnLights(sng.traffic_light_list_t list) {
    List<sng.traffic_light_t> out = new ArrayList<>();
    if (list == null || list.lights == null) return out;
    int n = Math.min(list.num_lights, list.lights.length);
    for (int i = 0; i < n; i++) {
      sng.traffic_light_t l = list.lights[i];
      if (l != null && finite(l.x) && finite(l.y) && finite(l.yaw) && finite(l.width)
          && l.width > 0) {
        out.add(l);
      }
    }
    return out;
  }

  // The stop line of a light in the view frame: its two ends, `width` apart across `yaw`.
  static Point2D.Double[] stopLineInView(sng.traffic_light_t l, sng.trajectory_t t) {
    double hx = -Math.sin(l.yaw) * l.width / 2, hy = Math.cos(l.yaw) * l.width / 2;
    return new Point2D.Double[] {worldToView(l.x - hx, l.y - hy, t),
                                 worldToView(l.x + hx, l.y + hy, t)};
  }

  static Color lightColor(byte state) {
    switch (state) {
      case sng.traffic_light_t.STATE_RED:
        return LIGHT_RED;
      case sng.traffic_light_t.STATE_YELLOW:
        return LIGHT_YELLOW;
      case sng.traffic_light_t.STATE_GREEN:
        return LIGHT_GREEN;
      default:
        return LIGHT_UNKNOWN;
    }
  }

  // "lights: N (red R, yellow Y, green G)" over the lights drawn (unknown = N - R - Y - G).
  static String lightsSummary(List<sng.traffic_light_t> lights) {
    int red = 0, yellow = 0, green = 0;
    for (sng.traffic_light_t l : lights) {
      if (l.state == sng.traffic_light_t.STATE_RED) red++;
      if (l.state == sng.traffic_light_t.STATE_YELLOW) yellow++;
      if (l.state == sng.traffic_light_t.STATE_GREEN) green++;
    }
    return String.format("lights: %d (red %d, yellow %d, green %d)", lights.size(), red, yellow,
                         green);
  }

  public static void draw(Graphics2D g, int w, int h, Scene scene) {
    g.setRenderingHint(RenderingHints.KEY_ANTIALIASING, RenderingHints.VALUE_ANTIALIAS_ON);
    g.setColor(new Color(30, 30, 34));
    g.fillRect(0, 0, w, h);
    sng.trajectory_t t = scene.trajectory;
    sng.sng_t nav = scene.sng;
    sng.route_t route = scene.route;
    boolean ego = t != null || nav != null;  // ego frame
    List<Point2D.Double> routePts = routeInView(route, t);
    sng.traffic_light_list_t lightList = scene.lights;
    List<sng.traffic_light_t> lights = drawnLights(lightList);
    List<Point2D.Double[]> stopLines = new ArrayList<>();
    for (sng.traffic_light_t l : lights) stopLines.add(stopLineInView(l, t));
    List<Point2D.Double> navPts = new ArrayList<>();
    List<Boolean> navMask = new ArrayList<>();
    if (nav != null && nav.valid != 0) {
      int n = Math.min(nav.num_points, Math.min(nav.x.length, nav.y.length));
      for (int i = 0; i < n; i++) {
        if (finite(nav.x[i]) && finite(nav.y[i])) {
          navPts.add(new Point2D.Double(nav.x[i], nav.y[i]));
          navMask.add(i < nav.mask.length && nav.mask[i] != 0);
        }
      }
    }
    List<Point2D.Double> planPts = new ArrayList<>();
    if (t != null) {
      planPts.add(new Point2D.Double(0, 0));
      int n = Math.min(t.num_poses, Math.min(t.x.length, t.y.length));
      for (int i = 0; i < n; i++) {
        if (finite(t.x[i]) && finite(t.y[i])) planPts.add(new Point2D.Double(t.x[i], t.y[i]));
      }
    }
    // The region shown: the plan and the path (ego frame, at least 20 m ahead and 15 m to each
    // side); the whole route and the stop lines (world frame).
    Rectangle2D.Double box;
    if (ego) {
      box = new Rectangle2D.Double(-5, -15, 25, 30);
      for (Point2D.Double p : planPts) box.add(p);
      for (Point2D.Double p : navPts) box.add(p);
    } else if (!routePts.isEmpty() || !stopLines.isEmpty()) {
      Point2D.Double p0 = routePts.isEmpty() ? stopLines.get(0)[0] : routePts.get(0);
      box = new Rectangle2D.Double(p0.x, p0.y, 0, 0);
      for (Point2D.Double p : routePts) box.add(p);
      for (Point2D.Double[] ends : stopLines) {
        box.add(ends[0]);
        box.add(ends[1]);
      }
      box.add(box.x - 10, box.y - 10);
      box.add(box.getMaxX() + 10, box.getMaxY() + 10);
    } else {
      g.setColor(Color.LIGHT_GRAY);
      g.drawString("waiting for trajectory_t, sng_t, route_t or traffic_light_list_t ...", 10, 20);
      return;
    }
    // Screen transform: ego frame x forward = up, y left = left; world x east = right, y north = up.
    int margin = 20, top = 66;  // four text lines above the drawing
    double span = Math.max(box.width, box.height);
    double scale = Math.min((w - 2.0 * margin) / (ego ? box.height : box.width),
                            (h - top - margin) / (ego ? box.width : box.height));
    if (!(scale > 0) || !finite(scale)) scale = 1;
    AffineTransform view = new AffineTransform();
    if (ego) {
      // screen u = cu - y * scale, v = cv - x * scale
      double cu = w / 2.0 + box.getCenterY() * scale;
      double cv = top + (h - top - margin) / 2.0 + box.getCenterX() * scale;
      view.setTransform(0, -scale, -scale, 0, cu, cv);
    } else {
      double cu = w / 2.0 - box.getCenterX() * scale;
      double cv = top + (h - top - margin) / 2.0 + box.getCenterY() * scale;
      view.setTransform(scale, 0, 0, -scale, cu, cv);
    }
    // grid, 10 m
    g.setColor(new Color(55, 55, 62));
    g.setStroke(new BasicStroke(1f));
    double grid = span > 400 ? 100 : 10;
    for (double a = Math.floor(box.x / grid) * grid; a <= box.getMaxX(); a += grid) {
      line(g, view, a, box.y, a, box.getMaxY());
    }
    for (double b = Math.floor(box.y / grid) * grid; b <= box.getMaxY(); b += grid) {
      line(g, view, box.x, b, box.getMaxX(), b);
    }
    // route
    g.setColor(ROUTE);
    g.setStroke(new BasicStroke(3f, BasicStroke.CAP_ROUND, BasicStroke.JOIN_ROUND));
    g.draw(view.createTransformedShape(polyline(routePts)));
    if (!ego && route != null) drawManeuvers(g, view, route, routePts);
    // stop lines, 6 px thick
    g.setStroke(new BasicStroke(6f, BasicStroke.CAP_BUTT, BasicStroke.JOIN_MITER));
    for (int i = 0; i < lights.size(); i++) {
      g.setColor(lightColor(lights.get(i).state));
      Point2D.Double[] ends = stopLines.get(i);
      g.draw(view.createTransformedShape(new Line2D.Double(ends[0], ends[1])));
    }
    if (ego) {  // the ego box: 4.9 x 2.0 m, rear axle 1.45 m behind its centre (planner defaults)
      g.setColor(EGO);
      Path2D.Double b = new Path2D.Double();
      b.moveTo(-1.0, -1.0);
      b.lineTo(3.9, -1.0);
      b.lineTo(3.9, 1.0);
      b.lineTo(-1.0, 1.0);
      b.closePath();
      g.fill(view.createTransformedShape(b));
    }
    // navigation path
    for (int i = 0; i < navPts.size(); i++) {
      Point2D q = view.transform(navPts.get(i), null);
      g.setColor(NAV);
      if (navMask.get(i)) {
        g.fillOval((int) q.getX() - 4, (int) q.getY() - 4, 8, 8);
      } else {
        g.drawOval((int) q.getX() - 4, (int) q.getY() - 4, 8, 8);
      }
    }
    // plan
    if (t != null) {
      Color c = t.valid == 0 ? PLAN_INVALID : t.status == 1 ? PLAN_OK : PLAN_FALLBACK;
      g.setColor(c);
      g.setStroke(new BasicStroke(2.5f, BasicStroke.CAP_ROUND, BasicStroke.JOIN_ROUND));
      g.draw(view.createTransformedShape(polyline(planPts)));
      for (Point2D.Double p : planPts.subList(Math.min(1, planPts.size()), planPts.size())) {
        Point2D q = view.transform(p, null);
        g.fillOval((int) q.getX() - 4, (int) q.getY() - 4, 8, 8);
      }
    }
    // text
    g.setFont(new Font(Font.SANS_SERIF, Font.PLAIN, 12));
    int y = 16;
    if (t != null) {
      String status = t.status >= 0 && t.status < STATUS.length ? STATUS[t.status] : "" + t.status;
      g.setColor(t.valid == 0 ? PLAN_INVALID : t.status == 1 ? PLAN_OK : PLAN_FALLBACK);
      g.drawString("plan: " + status + (t.valid == 0 ? " (not valid)" : "") + ", "
                   + t.num_poses + " poses" + (t.reason.isEmpty() ? "" : ": " + t.reason), 8, y);
      y += 16;
    }
    if (nav != null) {
      g.setColor(NAV);
      g.drawString("SNG: " + (nav.valid == 0 ? "not valid" : nav.text
                   + String.format("  (offset %.2f m, s %.1f m)", nav.lateral_offset, nav.route_s)),
                   8, y);
      y += 16;
    }
    if (route != null) {
      g.setColor(ROUTE);
      g.drawString(String.format("route %d: %d points, %d maneuvers%s", route.route_id,
                                 route.num_points, route.num_maneuvers,
                                 ego ? "" : " (world frame)"), 8, y);
      y += 16;
    }
    if (lightList != null) {
      g.setColor(Color.LIGHT_GRAY);
      g.drawString(lightsSummary(lights), 8, y);
    }
  }

  static void drawManeuvers(Graphics2D g, AffineTransform view, sng.route_t r,
                            List<Point2D.Double> pts) {
    if (pts.size() < 2) return;
    double[] cum = new double[pts.size()];
    for (int i = 1; i < pts.size(); i++) cum[i] = cum[i - 1] + pts.get(i).distance(pts.get(i - 1));
    g.setColor(Color.WHITE);
    for (sng.maneuver_t m : r.maneuvers) {
      if (m == null || !finite(m.s)) continue;
      int i = 1;
      while (i < cum.length - 1 && cum[i] < m.s) i++;
      double seg = cum[i] - cum[i - 1];
      double f = seg > 0 ? Math.max(0, Math.min(1, (m.s - cum[i - 1]) / seg)) : 0;
      Point2D.Double p = new Point2D.Double(pts.get(i - 1).x + f * (pts.get(i).x - pts.get(i - 1).x),
                                            pts.get(i - 1).y + f * (pts.get(i).y - pts.get(i - 1).y));
      Point2D q = view.transform(p, null);
      g.drawRect((int) q.getX() - 4, (int) q.getY() - 4, 8, 8);
      g.drawString("action " + m.action, (int) q.getX() + 6, (int) q.getY() - 6);
    }
  }

  static Path2D.Double polyline(List<Point2D.Double> pts) {
    Path2D.Double p = new Path2D.Double();
    for (int i = 0; i < pts.size(); i++) {
      if (i == 0) {
        p.moveTo(pts.get(i).x, pts.get(i).y);
      } else {
        p.lineTo(pts.get(i).x, pts.get(i).y);
      }
    }
    return p;
  }

  static void line(Graphics2D g, AffineTransform view, double x0, double y0, double x1,
                   double y1) {
    Point2D a = view.transform(new Point2D.Double(x0, y0), null);
    Point2D b = view.transform(new Point2D.Double(x1, y1), null);
    g.drawLine((int) a.getX(), (int) a.getY(), (int) b.getX(), (int) b.getY());
  }
}
