// SpyCheck: decode every message on an LCM bus the way lcm-spy does, without a screen.
//
//   CLASSPATH=<lcm.jar>:<sng_lcmtypes.jar>:<spycheck.jar> java SpyCheck <url> <seconds>
//
// lcm-spy finds message classes by scanning CLASSPATH (lcm.spy.LCMTypeDatabase) and maps each
// message to a class by the 64-bit fingerprint that starts it. This program does the same lookup
// and decode for every message it hears for <seconds>, then prints one line per channel,
// "channel <name> <type> <count>", and a final "undecodable <n>" line. Exit code 0.
import java.io.DataInput;
import java.util.Map;
import java.util.TreeMap;

import lcm.lcm.LCM;
import lcm.lcm.LCMDataInputStream;
import lcm.lcm.LCMSubscriber;
import lcm.spy.LCMTypeDatabase;

public class SpyCheck implements LCMSubscriber {
  private final LCMTypeDatabase types = new LCMTypeDatabase();
  private final Map<String, String> channelType = new TreeMap<>();
  private final Map<String, Integer> channelCount = new TreeMap<>();
  private int undecodable = 0;

  @Override
  public synchronized void messageReceived(LCM lcm, String channel, LCMDataInputStream ins) {
    String typeName = "?";
    try {
      byte[] data = new byte[ins.available()];
      ins.readFully(data);
      long fingerprint = 0;
      for (int i = 0; i < 8 && i < data.length; i++) {
        fingerprint = (fingerprint << 8) | (data[i] & 0xff);
      }
      Class<?> cls = types.getClassByFingerprint(fingerprint);
      if (cls == null) {
        undecodable++;
      } else {
        // Decode exactly as lcm-spy does: the generated DataInput constructor.
        cls.getConstructor(DataInput.class).newInstance(new LCMDataInputStream(data, 0, data.length));
        typeName = cls.getName();
      }
    } catch (Exception e) {
      undecodable++;
      typeName = "!" + e.getClass().getSimpleName();
    }
    channelType.put(channel, typeName);
    channelCount.merge(channel, 1, Integer::sum);
  }

  public static void main(String[] args) throws Exception {
    if (args.length != 2) {
      System.err.println("usage: SpyCheck <lcm-url> <seconds>");
      System.exit(2);
    }
    SpyCheck check = new SpyCheck();
    LCM lcm = new LCM(args[0]);
    lcm.subscribeAll(check);
    System.out.println("ready");
    System.out.flush();
    Thread.sleep((long) (Double.parseDouble(args[1]) * 1000));
    lcm.close();
    synchronized (check) {
      for (Map.Entry<String, String> e : check.channelType.entrySet()) {
        System.out.println("channel " + e.getKey() + " " + e.getValue() + " "
            + check.channelCount.get(e.getKey()));
      }
      System.out.println("undecodable " + check.undecodable);
    }
  }
}
