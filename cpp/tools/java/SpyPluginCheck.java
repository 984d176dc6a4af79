// SpyPluginCheck: the SNG lcm-spy plugin found, started and painted the way lcm-spy does it,
// without a screen (java -Djava.awt.headless=true).
//
//   CLASSPATH=<lcm.jar>:<sng_lcmtypes.jar>:<sng_spy_plugin.jar> \
//     java -Djava.awt.headless=true SpyPluginCheck OUT.png
//
// 1. lcm.util.ClassDiscoverer over the CLASSPATH, keeping the classes that implement
//    lcm.spy.SpyPlugin (lcm-spy's own discovery): one line "plugin <toString>" each.
// 2. "handles <type> <true|false>" for the project's published types.
// 3. For each of TRAJECTORY, SNG, ROUTE, TRAFFIC_LIGHTS: a ChannelData whose last message is a
//    scene (a plan along a left turn, its navigation path, the route, a red light on the route
//    ahead, a green one on the road turned into, a yellow one with x = NaN that is left out), the
//    plugin's action performed on a JDesktopPane as lcm-spy's PluginStarter does; "frames <n>" on
//    the desktop.
// 4. The last view painted at 640 x 480 into OUT.png; "pixels plan <n> nav <n> route <n> ego <n>
//    light_red <n> light_yellow <n> light_green <n> light_unknown <n>" in each colour, and
//    "text <lights line>" as the view writes it.
// 5. Scenes of lights only (world frame), painted off screen: "world <name> light_red <n>
//    light_green <n>" for the scene's list ("ok"), num_lights larger than the array ("long"),
//    num_lights negative ("negative"), a null element ("null").
// Exit code 0; 1 when the SNG plugin is not on the CLASSPATH; an exception from the plugin
// propagates (non-zero exit).
import java.awt.Color;
import java.awt.Graphics2D;
import java.awt.image.BufferedImage;
import java.io.File;
import java.lang.reflect.Constructor;
import java.util.ArrayList;
import java.util.List;

import javax.imageio.ImageIO;
import javax.swing.Action;
import javax.swing.JDesktopPane;
import javax.swing.JInternalFrame;

import lcm.spy.ChannelData;
import lcm.spy.SpyPlugin;
import lcm.util.ClassDiscoverer;

public class SpyPluginCheck {
  public static void main(String[] args) throws Exception {
    if (args.length != 1) {
      System.err.println("usage: SpyPluginCheck OUT.png");
      System.exit(2);
    }
    List<SpyPlugin> plugins = new ArrayList<>();
    ClassDiscoverer.findClasses((jar, cls) -> {
      Class<?> k = cls;
      for (Class<?> iface : k.getInterfaces()) {
        if (iface.equals(SpyPlugin.class)) {
          try {
            Constructor<?> c = k.getConstructor();
            plugins.add((SpyPlugin) c.newInstance());
          } catch (ReflectiveOperationException e) {
            System.out.println("cannot construct " + k + ": " + e);
          }
        }
      }
    });
    SpyPlugin ours = null;
    for (SpyPlugin p : plugins) {
      System.out.println("plugin " + p);
      if (p instanceof SngPlanPlugin && ours == null) ours = p;
    }
    if (ours == null) {
      System.out.println("SngPlanPlugin not found on the CLASSPATH");
      System.exit(1);
    }
    long[] fps = {sng.trajectory_t.LCM_FINGERPRINT, sng.sng_t.LCM_FINGERPRINT,
                  sng.route_t.LCM_FINGERPRINT, sng.traffic_light_list_t.LCM_FINGERPRINT,
                  sng.ego_state_t.LCM_FINGERPRINT,
                  sng.image_t.LCM_FINGERPRINT, sng.object_list_t.LCM_FINGERPRINT,
                  sng.planner_status_t.LCM_FINGERPRINT};
    String[] names = {"sng.trajectory_t", "sng.sng_t", "sng.route_t", "sng.traffic_light_list_t",
                      "sng.ego_state_t", "sng.image_t", "sng.object_list_t",
                      "sng.planner_status_t"};
    for (int i = 0; i < fps.length; i++) {
      System.out.println("handles " + names[i] + " " + ours.canHandle(fps[i]));
    }
    // lcm-spy names the action with getAction(null, null) before it starts the plugin.
    System.out.println("action " + ours.getAction(null, null).getValue(Action.NAME));

    JDesktopPane desktop = new JDesktopPane();
    desktop.setSize(640, 480);
    Object[] messages = {trajectory(), sngMessage(), route(), trafficLights()};
    String[] channels = {"TRAJECTORY", "SNG", "ROUTE", "TRAFFIC_LIGHTS"};
    for (int i = 0; i < messages.length; i++) {
      ChannelData cd = new ChannelData();
      cd.name = channels[i];
      cd.last = messages[i];
      cd.cls = messages[i].getClass();
      cd.fingerprint = fps[i];
      ours.getAction(desktop, cd).actionPerformed(null);
    }
    JInternalFrame[] frames = desktop.getAllFrames();
    System.out.println("frames " + frames.length);
    // Each view takes its channel's message when it paints (lcm-spy repaints them at 10 Hz);
    // the last one painted shows all four.
    BufferedImage img = new BufferedImage(640, 480, BufferedImage.TYPE_INT_RGB);
    for (JInternalFrame f : frames) {
      SngPlanPlugin.View view = (SngPlanPlugin.View) f.getContentPane();
      view.setSize(640, 480);
      Graphics2D g = img.createGraphics();
      view.paint(g);
      g.dispose();
    }
    ImageIO.write(img, "png", new File(args[0]));
    System.out.println("pixels plan " + count(img, SngPlanPlugin.PLAN_OK) + " nav "
                       + count(img, SngPlanPlugin.NAV) + " route " + count(img, SngPlanPlugin.ROUTE)
                       + " ego " + count(img, SngPlanPlugin.EGO) + lightPixels(img));
    System.out.println("text " + SngPlanPlugin.lightsSummary(
        SngPlanPlugin.drawnLights(SngPlanPlugin.SHARED.lights)));

    sng.traffic_light_list_t ok = trafficLights();
    sng.traffic_light_list_t longer = trafficLights();
    longer.num_lights = longer.lights.length + 3;
    sng.traffic_light_list_t negative = trafficLights();
    negative.num_lights = -1;
    sng.traffic_light_list_t withNull = trafficLights();
    withNull.lights[1] = null;
    Object[][] worlds = {{"ok", ok}, {"long", longer}, {"negative", negative}, {"null", withNull}};
    for (Object[] w : worlds) {
      SngPlanPlugin.Scene scene = new SngPlanPlugin.Scene();
      scene.offer(w[1]);
      BufferedImage wimg = new BufferedImage(640, 480, BufferedImage.TYPE_INT_RGB);
      Graphics2D g = wimg.createGraphics();
      SngPlanPlugin.draw(g, 640, 480, scene);
      g.dispose();
      System.out.println("world " + w[0] + " light_red " + count(wimg, SngPlanPlugin.LIGHT_RED)
                         + " light_green " + count(wimg, SngPlanPlugin.LIGHT_GREEN));
    }
    System.exit(0);  // the views' repaint timers would keep the JVM alive
  }

  static String lightPixels(BufferedImage img) {
    return " light_red " + count(img, SngPlanPlugin.LIGHT_RED) + " light_yellow "
        + count(img, SngPlanPlugin.LIGHT_YELLOW) + " light_green "
        + count(img, SngPlanPlugin.LIGHT_GREEN) + " light_unknown "
        + count(img, SngPlanPlugin.LIGHT_UNKNOWN);
  }

  static int count(BufferedImage img, Color c) {
    int n = 0;
    for (int y = 0; y < img.getHeight(); y++) {
      for (int x = 0; x < img.getWidth(); x++) {
        if ((img.getRGB(x, y) & 0xffffff) == (c.getRGB() & 0xffffff)) n++;
      }
    }
    return n;
  }

  // The ego at (100, 50) heading north; the plan turns left.
  static sng.trajectory_t trajectory() {
    sng.trajectory_t t = new sng.trajectory_t();
    t.valid = 1;
    t.status = sng.trajectory_t.STATUS_OK;
    t.reason = "";
    t.origin_x = 100;
    t.origin_y = 50;
    t.origin_yaw = Math.PI / 2;
    t.num_poses = 8;
    t.x = new double[8];
    t.y = new double[8];
    t.yaw = new double[8];
    t.t = new double[8];
    for (int k = 0; k < 8; k++) {
      double a = 0.15 * (k + 1);
      t.x[k] = 20 * Math.sin(a);
      t.y[k] = 20 * (1 - Math.cos(a));
      t.yaw[k] = a;
      t.t[k] = 0.5 * (k + 1);
    }
    return t;
  }

  static sng.sng_t sngMessage() {
    sng.sng_t s = new sng.sng_t();
    s.valid = 1;
    s.num_points = 4;
    s.x = new double[] {10, 20, 28, 33};
    s.y = new double[] {1, 4, 10, 18};
    s.mask = new byte[] {1, 1, 1, 0};
    s.text = "In 20 m (4 s), turn left.";
    s.spacing = 10;
    return s;
  }

  // North along x = 100, then west: the world frame of the trajectory above.
  static sng.route_t route() {
    sng.route_t r = new sng.route_t();
    r.route_id = 7;
    int n = 60;
    r.num_points = n;
    r.x = new double[n];
    r.y = new double[n];
    for (int i = 0; i < n; i++) {
      r.x[i] = i < 30 ? 100 : 100 - 2 * (i - 29);
      r.y[i] = i < 30 ? 2 * i : 58;
    }
    sng.maneuver_t m = new sng.maneuver_t();
    m.s = 58;
    m.action = 3;
    m.hint = 1;
    r.num_maneuvers = 1;
    r.maneuvers = new sng.maneuver_t[] {m};
    return r;
  }

  static sng.traffic_light_t light(long id, byte state, double x, double y, double yaw,
                                   double width) {
    sng.traffic_light_t l = new sng.traffic_light_t();
    l.id = id;
    l.state = state;
    l.x = x;
    l.y = y;
    l.yaw = yaw;
    l.width = width;
    return l;
  }

  // World frame of the route above: red 6 m ahead of the ego on the northbound road (a 7 m stop
  // line across it), green on the westbound road turned into (8 m ahead, 10 m left of the ego),
  // yellow with x = NaN (not drawn).
  static sng.traffic_light_list_t trafficLights() {
    sng.traffic_light_list_t list = new sng.traffic_light_list_t();
    list.utime = 1;
    list.lights = new sng.traffic_light_t[] {
        light(1, sng.traffic_light_t.STATE_RED, 100, 56, Math.PI / 2, 7),
        light(2, sng.traffic_light_t.STATE_GREEN, 90, 58, Math.PI, 7),
        light(3, sng.traffic_light_t.STATE_YELLOW, Double.NaN, 40, 0, 7)};
    list.num_lights = list.lights.length;
    return list;
  }
}
